// The syntax of .task programs. Syntax only: every name, type and placement
// rule is checked after the AST is built (compiler/sema). See docs/language.md.
parser grammar CanopyParser;

options { tokenVocab = CanopyLexer; }

program : item* EOF;

item
    : importDecl
    | fleetDecl
    | typeDecl
    | constDecl
    | varDecl
    | actionDecl
    | treeDecl
    ;

importDecl : IMPORT (qualifiedName | STRING) SEMI;
qualifiedName : IDENT (DOT IDENT)*;

fleetDecl : FLEET LBRACE fleetMember* RBRACE;
fleetMember
    : PLANNER IDENT (settings | SEMI)                # plannerMember
    | ROBOT TYPE IDENT (settings | SEMI)             # robotTypeMember
    | ROBOT robotNames COLON IDENT (settings | SEMI) # robotMember
    ;
robotNames : STAR | IDENT (COMMA IDENT)*;
settings : LBRACE setting* RBRACE;
setting : settingName ASSIGN expr SEMI;
settingName : IDENT | RECOVERY;

typeDecl : TYPE IDENT SEMI;
constDecl : CONST IDENT COLON typeRef ASSIGN expr SEMI;
varDecl : VAR IDENT COLON typeRef (ASSIGN expr)? SEMI;
typeRef : IDENT (LBRACKET RBRACKET)*;

actionDecl : (ACTION | CONDITION) IDENT LPAREN portList? RPAREN placement? SEMI;
treeDecl : TREE IDENT LPAREN portList? RPAREN placement? block;
portList : port (COMMA port)* COMMA?;
port : (IN | OUT)? IDENT COLON typeRef (ASSIGN expr)?;
placement : ON (PLANNER | ROBOT | IDENT);

block : LBRACE stmt* RBRACE;

stmt
    : varDecl                                                   # localVarStmt
    | compositeHead args? block                                 # compositeStmt
    | decoratorHead args? body                                  # decoratorStmt
    | ifStmt                                                    # ifStatement
    | WHILE expr block (ELSE block)?                            # whileStmt
    | FOR EACH IDENT COLON IDENT block                          # forEachStmt
    | CHECK expr SEMI                                           # checkStmt
    | expr (ASSIGN expr)? SEMI                                  # exprStmt
    ;
// `else if` is a loop, not recursion, so long chains cannot exhaust the stack.
ifStmt : IF expr block elseIf* (ELSE block)?;
elseIf : ELSE IF expr block;
body : block | stmt;

compositeHead
    : (REACTIVE | MEMORY)? SEQUENCE
    | REACTIVE? FALLBACK
    | PARALLEL ALL?
    | PIPELINE
    | ROUND_ROBIN
    | RECOVERY
    ;
decoratorHead
    : REPEAT
    | RETRY
    | INVERT
    | FORCE (SUCCESS | FAILURE)
    | TIMEOUT
    | DELAY
    | ONCE
    | THROTTLE
    | KEEP_RUNNING
    ;

args : LPAREN (arg (COMMA arg)* COMMA?)? RPAREN;
arg : (argName (ASSIGN | ARROW))? expr;
// Names that are keywords elsewhere still work as argument names:
// parallel(success = 2, failure = 1).
argName : IDENT | SUCCESS | FAILURE | ALL;

expr
    : primary                                           # primaryExpr
    | expr DOT IDENT                                    # memberExpr
    | expr LBRACKET expr RBRACKET                       # indexExpr
    | expr args                                         # callExpr
    | (MINUS | BANG) expr                               # unaryExpr
    | expr (STAR | SLASH | PERCENT) expr                # binaryExpr
    | expr (PLUS | MINUS) expr                          # binaryExpr
    | expr (LT | LE | GT | GE) expr                     # binaryExpr
    | expr (EQEQ | NEQ) expr                            # binaryExpr
    | expr ANDAND expr                                  # binaryExpr
    | expr OROR expr                                    # binaryExpr
    ;
primary
    : INT                                               # intLit
    | FLOAT                                             # floatLit
    | DURATION                                          # durationLit
    | STRING                                            # stringLit
    | (TRUE | FALSE)                                    # boolLit
    | IDENT                                             # nameRef
    | LPAREN expr RPAREN                                # parenExpr
    | LBRACKET (expr (COMMA expr)* COMMA?)? RBRACKET    # arrayLit
    ;
