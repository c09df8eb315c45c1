// The wall around ANTLR: the only file in canopy that includes ANTLR headers.
// It lexes and parses one .task file, turns ANTLR's errors into canopy
// diagnostics, and converts the parse tree into canopy's AST, after which the
// parse tree is freed. The parser does syntax only.

#include <antlr4-runtime.h>

#include <charconv>
#include <cmath>
#include <limits>

#include "CanopyLexer.h"
#include "CanopyParser.h"
#include "TokenScanner.h"
#include "canopy/compiler/syntax/parse.h"
#include "canopy/format/duration.h"

namespace canopy {
namespace {

using grammar::CanopyLexer;
using grammar::CanopyParser;
using P = CanopyParser;

// ------------------------------------------------------------------ positions

/// The position just past `text` when it starts at `start`.
SourcePos advancePos(SourcePos start, std::string_view text) {
  for (std::size_t i = 0; i < text.size(); ++i) {
    auto c = static_cast<unsigned char>(text[i]);
    if (c == '\n') {
      ++start.line;
      start.column = 1;
    } else if ((c & 0xC0) != 0x80) {
      ++start.column;
    }
  }
  return start;
}

/// Whether a token of this kind can contain a line break, so that its end
/// must be found by walking its text.
bool maySpanLines(std::size_t type) {
  return type == CanopyLexer::BLOCK_COMMENT || type == CanopyLexer::UNTERMINATED_COMMENT ||
         type == CanopyLexer::STRING || type == CanopyLexer::UNTERMINATED_STRING;
}

SourceRange tokenRange(FileId file, const antlr4::Token* t) {
  if (!t) return {};
  SourcePos begin{static_cast<std::uint32_t>(t->getLine()),
                  static_cast<std::uint32_t>(t->getCharPositionInLine() + 1)};
  if (t->getType() == antlr4::Token::EOF) return {file, begin, begin};
  // Token::getText() converts UTF-32 back to a fresh UTF-8 string; on every
  // range that was 11% of the front end's instructions. A one-line token ends
  // its length in code points (ANTLR's indices count code points, as columns
  // do) after its start. Tokens the error strategy conjured have no indices.
  std::size_t start = t->getStartIndex(), stop = t->getStopIndex();
  if (maySpanLines(t->getType()) || start == INVALID_INDEX || stop < start) {
    return {file, begin, advancePos(begin, t->getText())};
  }
  return {file, begin, {begin.line, begin.column + static_cast<std::uint32_t>(stop - start + 1)}};
}

/// The text of a context that matched one token. RuleContext::getText()
/// walks and joins all children, which was 6% of the front end.
std::string singleTokenText(antlr4::ParserRuleContext* ctx) {
  if (ctx->children.size() == 1) {
    if (auto* t = dynamic_cast<antlr4::tree::TerminalNode*>(ctx->children[0])) {
      return t->getSymbol()->getText();
    }
  }
  return ctx->getText();
}

// -------------------------------------------------------------------- errors

/// How a token kind reads in an error message: `;`, `sequence`, a name.
std::string describeTokenType(const antlr4::dfa::Vocabulary& vocab, std::size_t type) {
  switch (type) {
    case antlr4::Token::EOF:
      return "end of file";
    case CanopyLexer::IDENT:
      return "a name";
    case CanopyLexer::INT:
      return "an integer";
    case CanopyLexer::FLOAT:
      return "a number";
    case CanopyLexer::DURATION:
      return "a duration";
    case CanopyLexer::STRING:
      return "a string";
    default:
      break;
  }
  std::string literal = vocab.getLiteralName(type);
  if (literal.size() >= 2 && literal.front() == '\'') {
    return "`" + literal.substr(1, literal.size() - 2) + "`";
  }
  return vocab.getSymbolicName(type);
}

std::string describeToken(const antlr4::Token* t) {
  if (!t || t->getType() == antlr4::Token::EOF) return "end of file";
  std::string text = t->getText();
  if (text.size() > 40) text = text.substr(0, 37) + "...";
  return "`" + text + "`";
}

/// Replaces ANTLR's messages ("mismatched input ... expecting {...}") with
/// ones that read like a compiler's, and stops after a bounded number.
class SyntaxErrorStrategy : public antlr4::DefaultErrorStrategy {
 public:
  SyntaxErrorStrategy(FileId file, DiagnosticEngine& diags, std::uint32_t limit,
                      const std::vector<bool>& lexical_error)
      : file_(file), diags_(diags), limit_(limit), lexical_error_(lexical_error) {}

  std::uint32_t count() const { return count_; }

 protected:
  void reportNoViableAlternative(antlr4::Parser* parser,
                                 const antlr4::NoViableAltException& e) override {
    emit(e.getOffendingToken(), "unexpected " + describeToken(e.getOffendingToken()) +
                                    expectedSuffix(parser, e.getExpectedTokens()));
  }
  void reportInputMismatch(antlr4::Parser* parser,
                           const antlr4::InputMismatchException& e) override {
    emit(e.getOffendingToken(), "unexpected " + describeToken(e.getOffendingToken()) +
                                    expectedSuffix(parser, e.getExpectedTokens()));
  }
  void reportFailedPredicate(antlr4::Parser*, const antlr4::FailedPredicateException& e) override {
    emit(e.getOffendingToken(), "unexpected " + describeToken(e.getOffendingToken()));
  }
  void reportUnwantedToken(antlr4::Parser* parser) override {
    if (inErrorRecoveryMode(parser)) return;
    beginErrorCondition(parser);
    antlr4::Token* t = parser->getCurrentToken();
    emit(t, "unexpected " + describeToken(t) + expectedSuffix(parser, getExpectedTokens(parser)));
  }
  /// ANTLR's version asks the token's source for its input stream; scanned
  /// tokens have neither, so the placeholder is made here.
  antlr4::Token* getMissingSymbol(antlr4::Parser* parser) override {
    antlr4::Token* current = parser->getCurrentToken();
    antlr4::Token* previous = parser->getTokenStream()->LT(-1);
    if (current->getType() == antlr4::Token::EOF && previous) current = previous;
    std::size_t expected = getExpectedTokens(parser).getMinElement();
    auto token = std::make_unique<antlr4::CommonToken>(
        expected, "<missing " + describeTokenType(parser->getVocabulary(), expected) + ">");
    token->setLine(current->getLine());
    token->setCharPositionInLine(current->getCharPositionInLine());
    missing_.push_back(std::move(token));
    return missing_.back().get();
  }

  void reportMissingToken(antlr4::Parser* parser) override {
    if (inErrorRecoveryMode(parser)) return;
    beginErrorCondition(parser);
    antlr4::Token* t = parser->getCurrentToken();
    antlr4::misc::IntervalSet expected = getExpectedTokens(parser);
    std::string what = expected.size() == 1
                           ? describeTokenType(parser->getVocabulary(), expected.getMinElement())
                           : "one of " + listTokens(parser, expected);
    emit(t, "expected " + what + " before " + describeToken(t));
  }

 private:
  std::string listTokens(antlr4::Parser* parser, const antlr4::misc::IntervalSet& set) {
    std::vector<std::string> names;
    for (ssize_t type : set.toList()) {
      names.push_back(describeTokenType(parser->getVocabulary(), static_cast<std::size_t>(type)));
    }
    constexpr std::size_t kShown = 8;
    std::string out;
    for (std::size_t i = 0; i < names.size() && i < kShown; ++i) {
      if (i) out += i + 1 == names.size() ? " or " : ", ";
      out += names[i];
    }
    if (names.size() > kShown) out += ", ...";
    return out;
  }
  std::string expectedSuffix(antlr4::Parser* parser, const antlr4::misc::IntervalSet& set) {
    if (set.isEmpty()) return "";
    return "; expected " + listTokens(parser, set);
  }
  void emit(const antlr4::Token* t, std::string message) {
    // A token the lexer already complained about needs no second error.
    if (t && t->getTokenIndex() < lexical_error_.size() && lexical_error_[t->getTokenIndex()])
      return;
    if (++count_ > limit_) return;
    auto& d = diags_.report(DiagCode::E0005, tokenRange(file_, t), std::move(message));
    if (count_ == limit_) {
      d.notes.push_back({{}, "further syntax errors in this file are not shown"});
    }
  }

  FileId file_;
  DiagnosticEngine& diags_;
  std::uint32_t limit_;
  std::uint32_t count_ = 0;
  const std::vector<bool>& lexical_error_;
  std::vector<std::unique_ptr<antlr4::Token>> missing_;
};

// ------------------------------------------------------------------- builder

/// Converts ANTLR's parse tree into canopy's AST. Parse contexts can be
/// incomplete after error recovery, so every child access is guarded.
class AstBuilder {
 public:
  AstBuilder(FileId file, antlr4::CommonTokenStream& tokens, DiagnosticEngine& diags,
             const ParseOptions& options)
      : file_(file), tokens_(tokens), diags_(diags), options_(options) {}

  /// Parses and converts one top-level item at a time, freeing each item's
  /// parse tree before the next: the parse tree of a whole program would be
  /// most of the front end's memory and allocation time.
  void buildProgram(CanopyParser& parser, ast::Module& module) {
    while (tokens_.LA(1) != antlr4::Token::EOF) {
      std::size_t before = tokens_.index();
      if (ast::DeclPtr decl = buildItem(parser.item())) module.decls.push_back(std::move(decl));
      parser.getTreeTracker().reset();
      // Error recovery always moves on; this makes sure of it.
      if (tokens_.index() == before) tokens_.consume();
    }
  }

 private:
  // ----------------------------------------------------------- helpers

  SourceRange range(antlr4::ParserRuleContext* ctx) const {
    if (!ctx || !ctx->getStart()) return {};
    SourceRange begin = tokenRange(file_, ctx->getStart());
    const antlr4::Token* stop = ctx->getStop();
    if (!stop || stop->getTokenIndex() < ctx->getStart()->getTokenIndex()) return begin;
    return join(begin, tokenRange(file_, stop));
  }
  SourceRange range(antlr4::tree::TerminalNode* node) const {
    return node ? tokenRange(file_, node->getSymbol()) : SourceRange{};
  }
  ast::Ident ident(antlr4::tree::TerminalNode* node) const {
    if (!node || node->getSymbol()->getTokenIndex() == static_cast<std::size_t>(-1)) return {};
    return {node->getText(), range(node)};
  }
  /// The `///` lines directly above `ctx`, without their markers.
  std::string docComment(antlr4::ParserRuleContext* ctx) {
    if (!ctx || !ctx->getStart()) return {};
    std::string doc;
    for (antlr4::Token* t :
         tokens_.getHiddenTokensToLeft(ctx->getStart()->getTokenIndex(), CanopyLexer::DOC)) {
      std::string text = t->getText();
      std::size_t skip = text.size() > 3 && text[3] == ' ' ? 4 : 3;
      if (!doc.empty()) doc += '\n';
      doc.append(text, skip);
    }
    return doc;
  }

  /// Guards recursion: everything below a too-deep node is replaced by an
  /// error node, so no later pass recurses deeper than the limit either.
  struct DepthGuard {
    AstBuilder& b;
    bool ok;
    DepthGuard(AstBuilder& builder, SourceRange where)
        : b(builder), ok(++b.depth_ <= b.options_.max_nesting) {
      if (!ok && !b.reported_depth_) {
        b.reported_depth_ = true;
        b.diags_.report(DiagCode::E0006, where, "nesting deeper than {} levels",
                        b.options_.max_nesting);
      }
    }
    ~DepthGuard() { --b.depth_; }
  };

  // ------------------------------------------------------------- items

  ast::DeclPtr buildItem(P::ItemContext* ctx) {
    if (!ctx) return nullptr;
    ast::DeclPtr decl;
    antlr4::ParserRuleContext* inner = nullptr;
    if (auto* im = ctx->importDecl())
      decl = buildImport(im), inner = im;
    else if (auto* fl = ctx->fleetDecl())
      decl = buildFleet(fl), inner = fl;
    else if (auto* ty = ctx->typeDecl())
      decl = buildTypeDecl(ty), inner = ty;
    else if (auto* co = ctx->constDecl())
      decl = buildConst(co), inner = co;
    else if (auto* va = ctx->varDecl())
      decl = buildGlobalVar(va), inner = va;
    else if (auto* ac = ctx->actionDecl())
      decl = buildAction(ac), inner = ac;
    else if (auto* tr = ctx->treeDecl())
      decl = buildTree(tr), inner = tr;
    if (decl) {
      decl->range = range(inner);
      decl->doc = docComment(ctx);
    }
    return decl;
  }

  ast::DeclPtr buildImport(P::ImportDeclContext* ctx) {
    auto d = std::make_unique<ast::ImportDecl>();
    if (auto* q = ctx->qualifiedName()) {
      d->target = q->getText();
      d->target_range = range(q);
    } else if (auto* s = ctx->STRING()) {
      d->is_file = true;
      d->target = unescape(s);
      d->target_range = range(s);
    }
    return d;
  }

  ast::DeclPtr buildFleet(P::FleetDeclContext* ctx) {
    auto d = std::make_unique<ast::FleetDecl>();
    for (P::FleetMemberContext* m : ctx->fleetMember()) {
      ast::FleetMember member;
      member.range = range(m);
      member.doc = docComment(m);
      if (auto* p = dynamic_cast<P::PlannerMemberContext*>(m)) {
        member.kind = ast::FleetMemberKind::Planner;
        member.names.push_back(ident(p->IDENT()));
        member.settings = buildSettings(p->settings());
      } else if (auto* t = dynamic_cast<P::RobotTypeMemberContext*>(m)) {
        member.kind = ast::FleetMemberKind::RobotType;
        member.names.push_back(ident(t->IDENT()));
        member.settings = buildSettings(t->settings());
      } else if (auto* r = dynamic_cast<P::RobotMemberContext*>(m)) {
        P::RobotNamesContext* names = r->robotNames();
        bool open = names && names->STAR();
        member.kind = open ? ast::FleetMemberKind::OpenRobots : ast::FleetMemberKind::Robots;
        if (names) {
          for (auto* n : names->IDENT()) member.names.push_back(ident(n));
        }
        member.robot_type = ident(r->IDENT());
        member.settings = buildSettings(r->settings());
      } else {
        continue;
      }
      d->members.push_back(std::move(member));
    }
    return d;
  }

  std::vector<ast::Setting> buildSettings(P::SettingsContext* ctx) {
    std::vector<ast::Setting> out;
    if (!ctx) return out;
    for (P::SettingContext* s : ctx->setting()) {
      ast::Ident key;
      if (P::SettingNameContext* n = s->settingName()) key = {singleTokenText(n), range(n)};
      out.push_back({std::move(key), buildExpr(s->expr()), range(s)});
    }
    return out;
  }

  ast::DeclPtr buildTypeDecl(P::TypeDeclContext* ctx) {
    auto d = std::make_unique<ast::TypeDecl>();
    d->name = ident(ctx->IDENT());
    return d;
  }

  ast::TypeRef buildTypeRef(P::TypeRefContext* ctx) {
    ast::TypeRef t;
    if (!ctx) return t;
    t.name = ident(ctx->IDENT());
    std::size_t depth = ctx->LBRACKET().size();
    t.array_depth = static_cast<std::uint8_t>(std::min<std::size_t>(depth, 255));
    t.range = range(ctx);
    return t;
  }

  ast::VarDecl buildVar(antlr4::ParserRuleContext* ctx, antlr4::tree::TerminalNode* name,
                        P::TypeRefContext* type, P::ExprContext* init) {
    ast::VarDecl v;
    v.name = ident(name);
    v.type = buildTypeRef(type);
    if (init) v.init = buildExpr(init);
    v.range = range(ctx);
    return v;
  }

  ast::DeclPtr buildConst(P::ConstDeclContext* ctx) {
    auto d = std::make_unique<ast::ConstDecl>();
    d->var = buildVar(ctx, ctx->IDENT(), ctx->typeRef(), ctx->expr());
    if (!d->var.init) d->var.init = std::make_unique<ast::ErrorExpr>();
    return d;
  }

  ast::DeclPtr buildGlobalVar(P::VarDeclContext* ctx) {
    auto d = std::make_unique<ast::GlobalVarDecl>();
    d->var = buildVar(ctx, ctx->IDENT(), ctx->typeRef(), ctx->expr());
    return d;
  }

  std::vector<ast::Port> buildPorts(P::PortListContext* ctx) {
    std::vector<ast::Port> out;
    if (!ctx) return out;
    for (P::PortContext* p : ctx->port()) {
      ast::Port port;
      port.dir = p->OUT() ? ast::PortDir::Out : ast::PortDir::In;
      port.explicit_dir = p->IN() != nullptr;
      port.name = ident(p->IDENT());
      port.type = buildTypeRef(p->typeRef());
      if (p->expr()) port.default_value = buildExpr(p->expr());
      port.range = range(p);
      out.push_back(std::move(port));
    }
    return out;
  }

  ast::Placement buildPlacement(P::PlacementContext* ctx) {
    ast::Placement pl;
    if (!ctx) return pl;
    pl.range = range(ctx);
    if (ctx->PLANNER()) {
      pl.kind = ast::PlacementKind::Planner;
    } else if (ctx->ROBOT()) {
      pl.kind = ast::PlacementKind::AnyRobot;
    } else if (ctx->IDENT()) {
      pl.kind = ast::PlacementKind::RobotType;
      pl.robot_type = ident(ctx->IDENT());
    }
    return pl;
  }

  ast::DeclPtr buildAction(P::ActionDeclContext* ctx) {
    auto d = std::make_unique<ast::ActionDecl>();
    d->is_condition = ctx->CONDITION() != nullptr;
    d->name = ident(ctx->IDENT());
    d->ports = buildPorts(ctx->portList());
    d->placement = buildPlacement(ctx->placement());
    return d;
  }

  ast::DeclPtr buildTree(P::TreeDeclContext* ctx) {
    auto d = std::make_unique<ast::TreeDecl>();
    d->name = ident(ctx->IDENT());
    d->params = buildPorts(ctx->portList());
    d->placement = buildPlacement(ctx->placement());
    d->body = buildBlock(ctx->block());
    return d;
  }

  // -------------------------------------------------------- statements

  std::unique_ptr<ast::Block> buildBlock(P::BlockContext* ctx) {
    auto b = std::make_unique<ast::Block>();
    if (!ctx) return b;
    b->range = range(ctx);
    DepthGuard guard(*this, b->range);
    if (!guard.ok) return b;
    for (P::StmtContext* s : ctx->stmt()) {
      if (ast::StmtPtr stmt = buildStmt(s)) b->stmts.push_back(std::move(stmt));
    }
    return b;
  }

  ast::StmtPtr buildStmt(P::StmtContext* ctx) {
    if (!ctx) return nullptr;
    DepthGuard guard(*this, range(ctx));
    if (!guard.ok) return nullptr;
    ast::StmtPtr stmt = buildStmtInner(ctx);
    if (stmt) {
      stmt->range = range(ctx);
      stmt->doc = docComment(ctx);
    }
    return stmt;
  }

  ast::StmtPtr buildStmtInner(P::StmtContext* ctx) {
    if (auto* c = dynamic_cast<P::LocalVarStmtContext*>(ctx)) {
      auto s = std::make_unique<ast::LocalVarStmt>();
      if (auto* v = c->varDecl()) s->var = buildVar(v, v->IDENT(), v->typeRef(), v->expr());
      return s;
    }
    if (auto* c = dynamic_cast<P::CompositeStmtContext*>(ctx)) {
      auto s = std::make_unique<ast::CompositeStmt>();
      s->composite = compositeKind(c->compositeHead());
      s->keyword_range = range(c->compositeHead());
      s->args = buildArgs(c->args());
      s->body = buildBlock(c->block());
      return s;
    }
    if (auto* c = dynamic_cast<P::DecoratorStmtContext*>(ctx)) {
      auto s = std::make_unique<ast::DecoratorStmt>();
      s->decorator = decoratorKind(c->decoratorHead());
      s->keyword_range = range(c->decoratorHead());
      s->args = buildArgs(c->args());
      if (P::BodyContext* body = c->body()) {
        if (body->block())
          s->body = buildBlock(body->block());
        else
          s->body = buildStmt(body->stmt());
      }
      if (!s->body) s->body = std::make_unique<ast::Block>();
      return s;
    }
    if (auto* c = dynamic_cast<P::IfStatementContext*>(ctx)) return buildIf(c->ifStmt());
    if (auto* c = dynamic_cast<P::WhileStmtContext*>(ctx)) {
      auto s = std::make_unique<ast::WhileStmt>();
      s->cond = buildExpr(c->expr());
      s->body = buildBlock(c->block(0));
      if (c->ELSE()) s->otherwise = buildBlock(c->block(1));
      return s;
    }
    if (auto* c = dynamic_cast<P::ForEachStmtContext*>(ctx)) {
      auto s = std::make_unique<ast::ForEachStmt>();
      s->var = ident(c->IDENT(0));
      s->robot_type = ident(c->IDENT(1));
      s->body = buildBlock(c->block());
      return s;
    }
    if (auto* c = dynamic_cast<P::CheckStmtContext*>(ctx)) {
      auto s = std::make_unique<ast::CheckStmt>();
      s->cond = buildExpr(c->expr());
      return s;
    }
    if (auto* c = dynamic_cast<P::ExprStmtContext*>(ctx)) {
      if (c->ASSIGN()) {
        auto s = std::make_unique<ast::AssignStmt>();
        s->target = buildExpr(c->expr(0));
        s->value = buildExpr(c->expr(1));
        return s;
      }
      auto s = std::make_unique<ast::CallStmt>();
      s->call = buildExpr(c->expr(0));
      return s;
    }
    return nullptr;
  }

  /// `if a {} else if b {} else {}` becomes nested IfStmts, built from the
  /// last branch back so that no recursion follows the chain.
  ast::StmtPtr buildIf(P::IfStmtContext* ctx) {
    auto first = std::make_unique<ast::IfStmt>();
    if (!ctx) return first;
    // Each `else if` is one more level of IfStmt, so the chain counts toward
    // the nesting of everything inside it.
    std::vector<P::ElseIfContext*> else_ifs = ctx->elseIf();
    std::size_t room = options_.max_nesting > depth_ ? options_.max_nesting - depth_ : 0;
    if (else_ifs.size() >= room) {
      std::size_t keep = room > 0 ? room - 1 : 0;
      if (!reported_depth_) {
        reported_depth_ = true;
        diags_
            .report(DiagCode::E0006, range(else_ifs[keep]), "nesting deeper than {} levels",
                    options_.max_nesting)
            .notes.push_back({{}, "this `else if` chain counts one level per branch"});
      }
      else_ifs.resize(keep);
    }
    std::uint32_t chain = static_cast<std::uint32_t>(else_ifs.size());
    depth_ += chain;
    std::vector<P::BlockContext*> blocks = ctx->block();
    ast::StmtPtr tail;
    if (ctx->ELSE() && blocks.size() > 1) tail = buildBlock(blocks.back());
    for (auto it = else_ifs.rbegin(); it != else_ifs.rend(); ++it) {
      auto branch = std::make_unique<ast::IfStmt>();
      branch->range = range(*it);
      branch->cond = buildExpr((*it)->expr());
      branch->then = buildBlock((*it)->block());
      branch->otherwise = std::move(tail);
      tail = std::move(branch);
    }
    first->cond = buildExpr(ctx->expr());
    first->then = buildBlock(blocks.empty() ? nullptr : blocks.front());
    first->otherwise = std::move(tail);
    depth_ -= chain;
    return first;
  }

  static ast::CompositeKind compositeKind(P::CompositeHeadContext* h) {
    using K = ast::CompositeKind;
    if (!h) return K::Sequence;
    if (h->SEQUENCE())
      return h->REACTIVE() ? K::ReactiveSequence : h->MEMORY() ? K::MemorySequence : K::Sequence;
    if (h->FALLBACK()) return h->REACTIVE() ? K::ReactiveFallback : K::Fallback;
    if (h->PARALLEL()) return h->ALL() ? K::ParallelAll : K::Parallel;
    if (h->PIPELINE()) return K::Pipeline;
    if (h->ROUND_ROBIN()) return K::RoundRobin;
    return K::Recovery;
  }

  static ast::DecoratorKind decoratorKind(P::DecoratorHeadContext* h) {
    using K = ast::DecoratorKind;
    if (!h) return K::Invert;
    if (h->REPEAT()) return K::Repeat;
    if (h->RETRY()) return K::Retry;
    if (h->INVERT()) return K::Invert;
    if (h->FORCE()) return h->FAILURE() ? K::ForceFailure : K::ForceSuccess;
    if (h->TIMEOUT()) return K::Timeout;
    if (h->DELAY()) return K::Delay;
    if (h->ONCE()) return K::Once;
    if (h->THROTTLE()) return K::Throttle;
    return K::KeepRunning;
  }

  std::vector<ast::Arg> buildArgs(P::ArgsContext* ctx) {
    std::vector<ast::Arg> out;
    if (!ctx) return out;
    for (P::ArgContext* a : ctx->arg()) {
      ast::Arg arg;
      if (P::ArgNameContext* n = a->argName()) {
        arg.name = ast::Ident{singleTokenText(n), range(n)};
        arg.output = a->ARROW() != nullptr;
      }
      arg.value = buildExpr(a->expr());
      arg.range = range(a);
      out.push_back(std::move(arg));
    }
    return out;
  }

  // ------------------------------------------------------- expressions

  ast::ExprPtr errorExpr(antlr4::ParserRuleContext* ctx) {
    auto e = std::make_unique<ast::ErrorExpr>();
    e->range = range(ctx);
    return e;
  }

  ast::ExprPtr buildExpr(P::ExprContext* ctx) {
    if (!ctx || ctx->exception) return errorExpr(ctx);
    DepthGuard guard(*this, range(ctx));
    if (!guard.ok) return errorExpr(ctx);
    ast::ExprPtr e = buildExprInner(ctx);
    e->range = range(ctx);
    return e;
  }

  ast::ExprPtr buildExprInner(P::ExprContext* ctx) {
    if (auto* c = dynamic_cast<P::PrimaryExprContext*>(ctx)) return buildPrimary(c->primary());
    if (auto* c = dynamic_cast<P::MemberExprContext*>(ctx)) {
      auto e = std::make_unique<ast::MemberExpr>();
      e->base = buildExpr(c->expr());
      e->member = ident(c->IDENT());
      return e;
    }
    if (auto* c = dynamic_cast<P::IndexExprContext*>(ctx)) {
      auto e = std::make_unique<ast::IndexExpr>();
      e->base = buildExpr(c->expr(0));
      e->index = buildExpr(c->expr(1));
      return e;
    }
    if (auto* c = dynamic_cast<P::CallExprContext*>(ctx)) {
      auto e = std::make_unique<ast::CallExpr>();
      e->callee = buildExpr(c->expr());
      e->args = buildArgs(c->args());
      return e;
    }
    if (auto* c = dynamic_cast<P::UnaryExprContext*>(ctx)) {
      auto e = std::make_unique<ast::UnaryExpr>();
      e->op = c->BANG() ? ast::UnaryOp::Not : ast::UnaryOp::Neg;
      e->operand = buildExpr(c->expr());
      return e;
    }
    if (auto* c = dynamic_cast<P::BinaryExprContext*>(ctx)) {
      auto e = std::make_unique<ast::BinaryExpr>();
      e->op = binaryOp(c);
      e->lhs = buildExpr(c->expr(0));
      e->rhs = buildExpr(c->expr(1));
      return e;
    }
    return errorExpr(ctx);
  }

  /// The operator is the middle child; asking for each operator's token in
  /// turn scanned the children up to 13 times.
  static ast::BinaryOp binaryOp(P::BinaryExprContext* c) {
    using B = ast::BinaryOp;
    auto* op = c->children.size() == 3 ? dynamic_cast<antlr4::tree::TerminalNode*>(c->children[1])
                                       : nullptr;
    switch (op ? op->getSymbol()->getType() : static_cast<std::size_t>(CanopyLexer::OROR)) {
      case CanopyLexer::STAR:
        return B::Mul;
      case CanopyLexer::SLASH:
        return B::Div;
      case CanopyLexer::PERCENT:
        return B::Mod;
      case CanopyLexer::PLUS:
        return B::Add;
      case CanopyLexer::MINUS:
        return B::Sub;
      case CanopyLexer::LT:
        return B::Lt;
      case CanopyLexer::LE:
        return B::Le;
      case CanopyLexer::GT:
        return B::Gt;
      case CanopyLexer::GE:
        return B::Ge;
      case CanopyLexer::EQEQ:
        return B::Eq;
      case CanopyLexer::NEQ:
        return B::Ne;
      case CanopyLexer::ANDAND:
        return B::And;
      default:
        return B::Or;
    }
  }

  ast::ExprPtr buildPrimary(P::PrimaryContext* ctx) {
    if (!ctx || ctx->exception) return errorExpr(ctx);
    if (auto* c = dynamic_cast<P::IntLitContext*>(ctx)) return buildInt(c);
    if (auto* c = dynamic_cast<P::FloatLitContext*>(ctx)) {
      auto e = std::make_unique<ast::FloatLit>();
      e->spelling = singleTokenText(c);
      e->value = std::strtod(withoutUnderscores(e->spelling).c_str(), nullptr);
      if (!std::isfinite(e->value)) {
        diags_.report(DiagCode::E0007, range(ctx), "number `{}` is too large", e->spelling);
      }
      return e;
    }
    if (auto* c = dynamic_cast<P::DurationLitContext*>(ctx)) return buildDuration(c);
    if (auto* c = dynamic_cast<P::StringLitContext*>(ctx)) {
      auto e = std::make_unique<ast::StringLit>();
      e->value = unescape(c->STRING());
      return e;
    }
    if (auto* c = dynamic_cast<P::BoolLitContext*>(ctx)) {
      auto e = std::make_unique<ast::BoolLit>();
      e->value = c->TRUE() != nullptr;
      return e;
    }
    if (auto* c = dynamic_cast<P::NameRefContext*>(ctx)) {
      auto e = std::make_unique<ast::NameExpr>();
      e->name = singleTokenText(c);
      return e;
    }
    if (auto* c = dynamic_cast<P::ParenExprContext*>(ctx)) return buildExpr(c->expr());
    if (auto* c = dynamic_cast<P::ArrayLitContext*>(ctx)) {
      auto e = std::make_unique<ast::ArrayLit>();
      for (P::ExprContext* el : c->expr()) e->elements.push_back(buildExpr(el));
      return e;
    }
    return errorExpr(ctx);
  }

  static std::string withoutUnderscores(std::string_view s) {
    std::string out;
    for (char c : s) {
      if (c != '_') out += c;
    }
    return out;
  }

  ast::ExprPtr buildInt(P::IntLitContext* ctx) {
    auto e = std::make_unique<ast::IntLit>();
    std::string digits = withoutUnderscores(singleTokenText(ctx));
    auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), e->value);
    if (ec != std::errc()) {
      diags_.report(DiagCode::E0007, range(ctx), "integer `{}` does not fit in 64 bits",
                    singleTokenText(ctx));
    }
    return e;
  }

  ast::ExprPtr buildDuration(P::DurationLitContext* ctx) {
    auto e = std::make_unique<ast::DurationLit>();
    e->spelling = singleTokenText(ctx);
    // The lexer matched the syntax; what is left to refuse is a value out of range or finer
    // than a nanosecond.
    const format::DurationParse parsed = format::parseDuration(e->spelling);
    if (parsed) {
      e->nanoseconds = parsed.value->count();
    } else {
      diags_.report(DiagCode::E0007, range(ctx), "{}", parsed.error);
    }
    return e;
  }

  std::string unescape(antlr4::tree::TerminalNode* node) {
    if (!node) return {};
    std::string text = node->getText();
    std::string out;
    for (std::size_t i = 1; i + 1 < text.size(); ++i) {
      if (text[i] != '\\') {
        out += text[i];
        continue;
      }
      char c = text[++i];
      switch (c) {
        case 'n':
          out += '\n';
          break;
        case 't':
          out += '\t';
          break;
        case 'r':
          out += '\r';
          break;
        case '\\':
          out += '\\';
          break;
        case '"':
          out += '"';
          break;
        case '0':
          out += '\0';
          break;
        default: {
          SourceRange r = range(node);
          r.begin = advancePos(r.begin, std::string_view(text).substr(0, i - 1));
          r.end = advancePos(r.begin, std::string_view(text).substr(i - 1, 2));
          diags_.report(DiagCode::E0007, r, "unknown escape `\\{}` in string", std::string(1, c))
              .notes.push_back({{}, "the escapes are \\n \\t \\r \\\\ \\\" and \\0"});
          break;
        }
      }
    }
    return out;
  }

  FileId file_;
  antlr4::CommonTokenStream& tokens_;
  DiagnosticEngine& diags_;
  const ParseOptions& options_;
  std::uint32_t depth_ = 0;
  bool reported_depth_ = false;
};

// ------------------------------------------------------------ lexical checks

/// Reports the lexer's error tokens and marks them, so the parser's errors
/// about the same tokens can be skipped.
std::vector<bool> reportLexicalErrors(FileId file, const std::vector<antlr4::Token*>& tokens,
                                      DiagnosticEngine& diags, std::uint32_t limit) {
  std::vector<bool> marked(tokens.size(), false);
  std::uint32_t count = 0;
  for (antlr4::Token* t : tokens) {
    DiagCode code;
    std::string message;
    switch (t->getType()) {
      case CanopyLexer::STRAY: {
        code = DiagCode::E0002;
        std::string text = t->getText();
        unsigned char c = text.empty() ? 0 : static_cast<unsigned char>(text[0]);
        message = c < 0x20 || c == 0x7F ? fmt::format("unexpected control character U+{:04X}", c)
                                        : fmt::format("unexpected character `{}`", text);
        break;
      }
      case CanopyLexer::UNTERMINATED_STRING:
        code = DiagCode::E0003;
        message = "string is not closed before the end of the line";
        break;
      case CanopyLexer::UNTERMINATED_COMMENT:
        code = DiagCode::E0004;
        message = "block comment is not closed";
        break;
      default:
        continue;
    }
    marked[t->getTokenIndex()] = true;
    if (++count > limit) continue;
    SourceRange r = tokenRange(file, t);
    if (code == DiagCode::E0004) r.end = {r.begin.line, r.begin.column + 2};
    diags.report(code, r, std::move(message));
  }
  return marked;
}

/// Rejects input nested deeper than the parser can recurse, token by token
/// as the scanner makes them, so a hostile file stops early. Counts open
/// brackets plus runs of prefix constructs (unary operators, decorators),
/// which nest without brackets, and the operators of one statement: ANTLR's
/// time and memory grow with those (its parse tree is as deep as a
/// left-associative chain is long).
class NestingCheck {
 public:
  static constexpr std::uint32_t kMaxOperators = 20'000;

  NestingCheck(FileId file, DiagnosticEngine& diags, std::uint32_t limit)
      : file_(file), diags_(diags), limit_(limit) {}

  /// Takes the next token; false once the input is refused.
  bool accept(const antlr4::Token* t) {
    if (t->getChannel() != antlr4::Token::DEFAULT_CHANNEL) return true;
    std::size_t type = t->getType();
    switch (type) {
      case CanopyLexer::LPAREN:
      case CanopyLexer::LBRACKET:
      case CanopyLexer::LBRACE:
        ++brackets_;
        if (type == CanopyLexer::LBRACE) prefix_run_ = operators_ = 0;
        break;
      case CanopyLexer::RPAREN:
      case CanopyLexer::RBRACKET:
      case CanopyLexer::RBRACE:
        if (brackets_) --brackets_;
        if (type == CanopyLexer::RBRACE) prefix_run_ = operators_ = 0;
        break;
      case CanopyLexer::SEMI:
        operators_ = 0;
        [[fallthrough]];
      case CanopyLexer::COMMA:
        prefix_run_ = 0;
        break;
      case CanopyLexer::PLUS:
      case CanopyLexer::STAR:
      case CanopyLexer::SLASH:
      case CanopyLexer::PERCENT:
      case CanopyLexer::LT:
      case CanopyLexer::LE:
      case CanopyLexer::GT:
      case CanopyLexer::GE:
      case CanopyLexer::EQEQ:
      case CanopyLexer::NEQ:
      case CanopyLexer::ANDAND:
      case CanopyLexer::OROR:
      case CanopyLexer::DOT:
        if (++operators_ > kMaxOperators) return reportOperators(t);
        break;
      case CanopyLexer::BANG:
      case CanopyLexer::REPEAT:
      case CanopyLexer::RETRY:
      case CanopyLexer::INVERT:
      case CanopyLexer::FORCE:
      case CanopyLexer::TIMEOUT:
      case CanopyLexer::DELAY:
      case CanopyLexer::ONCE:
      case CanopyLexer::THROTTLE:
      case CanopyLexer::KEEP_RUNNING:
        ++prefix_run_;
        break;
      case CanopyLexer::MINUS: {
        bool after_operand = previous_ == CanopyLexer::IDENT || previous_ == CanopyLexer::INT ||
                             previous_ == CanopyLexer::FLOAT ||
                             previous_ == CanopyLexer::DURATION ||
                             previous_ == CanopyLexer::STRING || previous_ == CanopyLexer::RPAREN ||
                             previous_ == CanopyLexer::RBRACKET || previous_ == CanopyLexer::TRUE ||
                             previous_ == CanopyLexer::FALSE;
        if (!after_operand)
          ++prefix_run_;
        else if (++operators_ > kMaxOperators)
          return reportOperators(t);
        break;
      }
      default:
        break;
    }
    previous_ = type;
    if (brackets_ + prefix_run_ > limit_) {
      diags_.report(DiagCode::E0006, tokenRange(file_, t), "nesting deeper than {} levels", limit_)
          .notes.push_back({{}, "split the expression or tree into smaller named trees"});
      return false;
    }
    return true;
  }

 private:
  bool reportOperators(const antlr4::Token* t) {
    diags_
        .report(DiagCode::E0006, tokenRange(file_, t), "more than {} operators in one statement",
                kMaxOperators)
        .notes.push_back({{}, "split the expression over several variables"});
    return false;
  }

  FileId file_;
  DiagnosticEngine& diags_;
  std::uint32_t limit_;
  std::uint32_t brackets_ = 0, prefix_run_ = 0, operators_ = 0;
  std::size_t previous_ = antlr4::Token::INVALID_TYPE;
};

/// Refuses text that is larger or has longer lines than any real program, so
/// that ANTLR never sees it (E0009).
bool checkSize(const SourceFile& file, DiagnosticEngine& diags) {
  const std::string& text = file.text();
  if (text.size() > kMaxSourceBytes) {
    diags.report(DiagCode::E0009, {file.id(), {1, 1}, {1, 2}},
                 "the file is {} MiB; canopy reads sources of up to {} MiB", text.size() >> 20,
                 kMaxSourceBytes >> 20);
    return false;
  }
  std::uint32_t line = 1;
  for (std::size_t begin = 0; begin < text.size(); ++line) {
    std::size_t end = text.find('\n', begin);
    if (end == std::string::npos) end = text.size();
    if (end - begin > kMaxLineBytes) {
      diags.report(DiagCode::E0009, {file.id(), {line, 1}, {line, 2}},
                   "line {} is {} bytes long; lines are limited to {} bytes", line, end - begin,
                   kMaxLineBytes);
      return false;
    }
    begin = end + 1;
  }
  return true;
}

}  // namespace

std::unique_ptr<ast::Module> parseModule(const SourceFile& file, DiagnosticEngine& diags,
                                         const ParseOptions& options) {
  auto module = std::make_unique<ast::Module>();
  module->file = file.id();

  if (!checkSize(file, diags)) return module;
  SourcePos bad;
  if (!validateUtf8(file.text(), bad)) {
    diags.report(DiagCode::E0001, {file.id(), bad, {bad.line, bad.column + 1}},
                 "invalid UTF-8 byte sequence; is this a .task file?");
    return module;
  }

  // TokenScanner produces exactly the tokens of CanopyLexer.g4, much faster
  // than ANTLR's generated lexer (see TokenScanner.h).
  NestingCheck nesting(file.id(), diags, options.max_nesting);
  bool nesting_ok = true;
  antlr4::ListTokenSource source(parse::scanTokens(
      file.text(), [&](const antlr4::Token& t) { return nesting_ok = nesting.accept(&t); }));
  antlr4::CommonTokenStream tokens(&source);
  tokens.fill();
  const std::vector<antlr4::Token*> all = tokens.getTokens();

  for (antlr4::Token* t : all) {
    std::size_t ch = t->getChannel();
    if (ch == CanopyLexer::DOC || ch == CanopyLexer::COMMENTS) {
      module->comments.push_back({tokenRange(file.id(), t), t->getText(), ch == CanopyLexer::DOC});
    }
  }
  std::vector<bool> lexical = reportLexicalErrors(file.id(), all, diags, options.max_syntax_errors);
  if (!nesting_ok) return module;

  CanopyParser parser(&tokens);
  parser.removeErrorListeners();
  auto strategy =
      std::make_shared<SyntaxErrorStrategy>(file.id(), diags, options.max_syntax_errors, lexical);
  parser.setErrorHandler(strategy);
  AstBuilder builder(file.id(), tokens, diags, options);
  builder.buildProgram(parser, *module);
  return module;
}

}  // namespace canopy
