#!/usr/bin/env node
// Checks the extension without VS Code: the JSON files parse and are wired
// together, every regex compiles (JavaScript's engine standing in for
// Oniguruma, so the grammar sticks to their common syntax), every keyword of
// the lexer grammar is highlighted, and sample lines get the scopes the
// README promises. Usage: node check-grammar.js path/to/CanopyLexer.g4
'use strict';
const fs = require('fs');
const path = require('path');

const root = path.join(__dirname, '..');
const failures = [];
const fail = (message) => failures.push(message);
const readJson = (file) => JSON.parse(fs.readFileSync(path.join(root, file), 'utf8'));

const pkg = readJson('package.json');
const langConfig = readJson('language-configuration.json');
const language = pkg.contributes.languages[0];
const grammarEntry = pkg.contributes.grammars[0];
const grammar = readJson(grammarEntry.path);

if (!language.extensions.includes('.task')) fail('language does not claim .task');
if (grammarEntry.language !== language.id) fail('grammar is not attached to the language');
if (grammarEntry.scopeName !== grammar.scopeName) fail('scopeName differs from the grammar\'s');
if (!fs.existsSync(path.join(root, language.configuration))) fail('language configuration missing');
if (langConfig.comments.lineComment !== '//') fail('line comment is not //');
if (JSON.stringify(langConfig.comments.blockComment) !== '["/*","*/"]') fail('block comment is not /* */');
for (const [open, close] of [['{', '}'], ['(', ')'], ['[', ']'], ['"', '"']]) {
  if (!langConfig.autoClosingPairs.some((p) => p.open === open && p.close === close)) {
    fail(`no auto-closing pair ${open}${close}`);
  }
}
for (const key of ['increaseIndentPattern', 'decreaseIndentPattern']) new RegExp(langConfig.indentationRules[key]);
if (!new RegExp(langConfig.indentationRules.increaseIndentPattern).test('tree T() {')) fail('`{` does not indent');
if (!new RegExp(langConfig.indentationRules.decreaseIndentPattern).test('  }')) fail('`}` does not outdent');

// Rules in the order TextMate tries them at one position, includes expanded.
function flatten(patterns, seen = new Set()) {
  const rules = [];
  for (const p of patterns) {
    if (p.include) {
      const name = p.include.replace(/^#/, '');
      if (seen.has(name)) continue;
      const target = grammar.repository[name];
      if (!target) { fail(`include of unknown rule ${p.include}`); continue; }
      rules.push(...flatten(target.patterns || [target], new Set([...seen, name])));
    } else {
      rules.push(p);
    }
  }
  return rules;
}
const compile = (source, where) => {
  try { return new RegExp(source, 'g'); } catch (e) { fail(`${where}: ${e.message}`); return /$^/g; }
};
const rules = flatten(grammar.patterns).map((r, i) => ({
  ...r,
  re: compile(r.match || r.begin, `rule ${i}`),
  endRe: r.end ? compile(r.end, `rule ${i} end`) : null,
  inner: r.patterns ? r.patterns.map((p, j) => ({ ...p, re: compile(p.match, `rule ${i}.${j}`) })) : [],
}));

// A one-line tokenizer: at each position the earliest match wins, ties go to
// the rule listed first, as in TextMate. Returns [text, scope] pairs.
function tokenize(line) {
  const out = [];
  let pos = 0;
  while (pos < line.length) {
    let best = null;
    for (const rule of rules) {
      rule.re.lastIndex = pos;
      const m = rule.re.exec(line);
      if (m && m[0].length > 0 && (!best || m.index < best.m.index)) best = { rule, m };
    }
    if (!best) break;
    const { rule, m } = best;
    if (rule.endRe) {
      // Inside: an inner pattern (an escape) that starts before the end wins.
      let at = m.index + m[0].length;
      let end = line.length;
      for (;;) {
        rule.endRe.lastIndex = at;
        const e = rule.endRe.exec(line);
        const inner = rule.inner
          .map((p) => { p.re.lastIndex = at; return p.re.exec(line); })
          .filter((x) => x && (!e || x.index < e.index))
          .sort((a, b) => a.index - b.index)[0];
        if (inner) { at = inner.index + inner[0].length; continue; }
        if (e) end = e.index + e[0].length;
        break;
      }
      out.push([line.slice(m.index, end), rule.name]);
      pos = end;
      continue;
    }
    if (rule.captures) {
      for (const [group, { name }] of Object.entries(rule.captures)) {
        if (m[group] !== undefined) out.push([m[group], name]);
      }
    } else {
      out.push([m[0], rule.name]);
    }
    pos = m.index + m[0].length;
  }
  return out;
}
const scopeOf = (line, text) => {
  const token = tokenize(line).find(([t]) => t === text);
  return token ? token[1] : undefined;
};
function expectScope(line, text, prefix) {
  const scope = scopeOf(line, text);
  if (!scope || !scope.startsWith(prefix)) fail(`in \`${line}\`, \`${text}\` is ${scope}, expected ${prefix}*`);
}

// Every keyword of the lexer is highlighted as a keyword (or a storage word).
const lexerPath = process.argv[2] || path.join(root, '..', '..', 'grammar', 'CanopyLexer.g4');
const lexer = fs.readFileSync(lexerPath, 'utf8');
const keywords = [...lexer.matchAll(/^[A-Z_]+\s*:\s*'([a-z_]+)'\s*;/gm)].map((m) => m[1]);
if (keywords.length < 30) fail(`found only ${keywords.length} keywords in ${lexerPath}`);
for (const kw of keywords) {
  const scope = scopeOf(`${kw} `, kw);
  if (!scope || !/^(keyword|storage|constant\.language)\./.test(scope)) {
    fail(`keyword \`${kw}\` is scoped ${scope}`);
  }
}

expectScope('/// Plans a path.', '/// Plans a path.', 'comment.line.triple-slash.documentation');
expectScope('// not a doc', '// not a doc', 'comment.line.double-slash');
expectScope('x; /* block */ y', '/* block */', 'comment.block');
expectScope('Wait(500ms);', '500ms', 'constant.numeric.duration');
expectScope('Wait(1.5s);', '1.5s', 'constant.numeric.duration');
expectScope('Wait(2min);', '2min', 'constant.numeric.duration');
expectScope('x = 1.57;', '1.57', 'constant.numeric.float');
expectScope('x = 42;', '42', 'constant.numeric.integer');
expectScope('ClearCostmap(map = "a\\"b");', '"a\\"b"', 'string.quoted.double');
expectScope('tree Navigate(goal: Pose2D) on Turtle {', 'Navigate', 'entity.name.function');
expectScope('action Spin(in angle: float) on robot;', 'Spin', 'entity.name.function');
expectScope('condition IsBatteryLow() on robot;', 'IsBatteryLow', 'entity.name.function');
expectScope('  robot type Turtle { tick = 50ms; }', 'type', 'storage.type.robot');
expectScope('  robot type Turtle { tick = 50ms; }', 'Turtle', 'entity.name.type.robot');
expectScope('r1.Navigate(goal = g);', 'r1', 'variable.other.robot');
expectScope('r1.Navigate(goal = g);', 'Navigate', 'entity.name.function.call');
expectScope('  FollowPath(path = p);', 'FollowPath', 'entity.name.function.call');
expectScope('  retry(3) FollowPath(path = p);', 'retry', 'keyword.control.decorator');
expectScope('  if ok == true {', 'true', 'constant.language.boolean');
expectScope('  ComputePathToPose(goal = g, path -> p);', '->', 'keyword.operator.arrow');

if (failures.length) {
  for (const f of failures) console.error(`FAIL: ${f}`);
  process.exit(1);
}
console.log(`ok: ${keywords.length} keywords, ${rules.length} rules`);
