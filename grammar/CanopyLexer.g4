// The lexical structure of .task programs. See docs/language.md.
lexer grammar CanopyLexer;

// Doc comments (`///`) are kept for node descriptions; ordinary comments are
// kept for the formatter. Neither reaches the parser.
channels { DOC, COMMENTS }

IMPORT    : 'import';
FLEET     : 'fleet';
PLANNER   : 'planner';
ROBOT     : 'robot';
TYPE      : 'type';
CONST     : 'const';
VAR       : 'var';
ACTION    : 'action';
CONDITION : 'condition';
TREE      : 'tree';
ON        : 'on';
IN        : 'in';
OUT       : 'out';
IF        : 'if';
ELSE      : 'else';
WHILE     : 'while';
FOR       : 'for';
EACH      : 'each';
CHECK     : 'check';
TRUE      : 'true';
FALSE     : 'false';

SEQUENCE    : 'sequence';
FALLBACK    : 'fallback';
REACTIVE    : 'reactive';
MEMORY      : 'memory';
PARALLEL    : 'parallel';
ALL         : 'all';
PIPELINE    : 'pipeline';
ROUND_ROBIN : 'round_robin';
RECOVERY    : 'recovery';

REPEAT       : 'repeat';
RETRY        : 'retry';
INVERT       : 'invert';
FORCE        : 'force';
SUCCESS      : 'success';
FAILURE      : 'failure';
TIMEOUT      : 'timeout';
DELAY        : 'delay';
ONCE         : 'once';
THROTTLE     : 'throttle';
KEEP_RUNNING : 'keep_running';

LBRACE   : '{';
RBRACE   : '}';
LPAREN   : '(';
RPAREN   : ')';
LBRACKET : '[';
RBRACKET : ']';
SEMI     : ';';
COLON    : ':';
COMMA    : ',';
DOT      : '.';
ARROW    : '->';
EQEQ     : '==';
NEQ      : '!=';
LE       : '<=';
GE       : '>=';
LT       : '<';
GT       : '>';
ANDAND   : '&&';
OROR     : '||';
ASSIGN   : '=';
PLUS     : '+';
MINUS    : '-';
STAR     : '*';
SLASH    : '/';
PERCENT  : '%';
BANG     : '!';

// A number with a unit is a duration: 500ms, 2s, 1.5min. Longest match makes
// `500ms` one token rather than `500` followed by `ms`.
DURATION : DIGITS ('.' DIGITS)? ('ns' | 'us' | 'ms' | 's' | 'min' | 'h');
FLOAT    : DIGITS '.' DIGITS EXPONENT? | DIGITS EXPONENT;
INT      : DIGITS;
STRING   : '"' (ESC | ~["\\\r\n])* '"';
IDENT    : [A-Za-z_] [A-Za-z0-9_]*;

DOC_COMMENT   : '///' ~[\r\n]* -> channel(DOC);
LINE_COMMENT  : '//' ~[\r\n]* -> channel(COMMENTS);
BLOCK_COMMENT : '/*' .*? '*/' -> channel(COMMENTS);
WS            : [ \t\r\n\f]+ -> skip;

// Anything else becomes a token the parser never expects, so the error names
// the exact character instead of the lexer giving up.
UNTERMINATED_STRING  : '"' (ESC | ~["\\\r\n])*;
// Only a comment with no `*/` anywhere after it: longest match must not
// prefer this rule over BLOCK_COMMENT.
UNTERMINATED_COMMENT : '/*' (~'*' | '*'+ ~[*/])* '*'* EOF;
STRAY                : .;

fragment DIGITS   : [0-9]+ ('_' [0-9]+)*;
fragment EXPONENT : [eE] [+-]? [0-9]+;
fragment ESC      : '\\' .;
