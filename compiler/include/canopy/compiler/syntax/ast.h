#pragma once
/// canopy's AST: what a .task file says, with a source range on every node.
/// Built by the parser (compiler/src/syntax/parse/), annotated in place by semantic
/// analysis (the `// sema:` fields), read by every later stage. Nothing here
/// knows about ANTLR.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "canopy/compiler/syntax/source.h"
#include "canopy/compiler/syntax/types.h"

namespace canopy {
struct Symbol;  // sema.h
}

namespace canopy::ast {

struct Ident {
  std::string name;
  SourceRange range;
};

struct TypeRef {
  Ident name;
  std::uint8_t array_depth = 0;
  SourceRange range;
};

// ---------------------------------------------------------------- expressions

enum class ExprKind : std::uint8_t {
  Int,
  Float,
  Duration,
  String,
  Bool,
  Name,
  Member,
  Index,
  Call,
  Unary,
  Binary,
  Array,
  Error
};
enum class UnaryOp : std::uint8_t { Neg, Not };
enum class BinaryOp : std::uint8_t { Mul, Div, Mod, Add, Sub, Lt, Le, Gt, Ge, Eq, Ne, And, Or };

const char* spelling(UnaryOp op);
const char* spelling(BinaryOp op);
/// Binding strength, higher binds tighter (for printing with minimal parentheses).
int precedence(BinaryOp op);

struct Expr {
  ExprKind kind;
  SourceRange range;
  Type type;  // sema: the checked type (Void for a node call)

  explicit Expr(ExprKind k) : kind(k) {}
  virtual ~Expr() = default;
  template <typename T>
  T& as() {
    return static_cast<T&>(*this);
  }
  template <typename T>
  const T& as() const {
    return static_cast<const T&>(*this);
  }
};
using ExprPtr = std::unique_ptr<Expr>;

struct IntLit : Expr {
  std::int64_t value = 0;
  IntLit() : Expr(ExprKind::Int) {}
};
struct FloatLit : Expr {
  double value = 0;
  std::string spelling;  ///< as written, so the formatter keeps `1.50` as `1.50`
  FloatLit() : Expr(ExprKind::Float) {}
};
struct DurationLit : Expr {
  std::int64_t nanoseconds = 0;
  std::string spelling;  ///< as written: `500ms`
  DurationLit() : Expr(ExprKind::Duration) {}
};
struct StringLit : Expr {
  std::string value;  ///< unescaped
  StringLit() : Expr(ExprKind::String) {}
};
struct BoolLit : Expr {
  bool value = false;
  BoolLit() : Expr(ExprKind::Bool) {}
};
struct NameExpr : Expr {
  std::string name;
  const Symbol* symbol = nullptr;  // sema
  NameExpr() : Expr(ExprKind::Name) {}
};
struct MemberExpr : Expr {
  ExprPtr base;
  Ident member;
  MemberExpr() : Expr(ExprKind::Member) {}
};
struct IndexExpr : Expr {
  ExprPtr base;
  ExprPtr index;
  IndexExpr() : Expr(ExprKind::Index) {}
};

/// One argument: positional `x`, named `goal = x`, or an output `path -> p`.
struct Arg {
  std::optional<Ident> name;
  bool output = false;  ///< written with `->`
  ExprPtr value;
  SourceRange range;
  int port = -1;  // sema: index of the bound port or parameter
};

struct CallExpr : Expr {
  ExprPtr callee;  ///< NameExpr `Foo`, or MemberExpr `r1.Foo` for a call on a robot
  std::vector<Arg> args;
  const Symbol* target = nullptr;  // sema: the action, condition, tree or builtin called
  const Symbol* robot = nullptr;   // sema: the robot named before the dot, if any
  CallExpr() : Expr(ExprKind::Call) {}
};
struct UnaryExpr : Expr {
  UnaryOp op;
  ExprPtr operand;
  UnaryExpr() : Expr(ExprKind::Unary) {}
};
struct BinaryExpr : Expr {
  BinaryOp op;
  ExprPtr lhs, rhs;
  BinaryExpr() : Expr(ExprKind::Binary) {}
};
struct ArrayLit : Expr {
  std::vector<ExprPtr> elements;
  ArrayLit() : Expr(ExprKind::Array) {}
};
/// Stands in for an expression that failed to parse, so later stages need
/// no null checks.
struct ErrorExpr : Expr {
  ErrorExpr() : Expr(ExprKind::Error) {}
};

// ------------------------------------------------------------- tree statements

enum class StmtKind : std::uint8_t {
  Block,
  LocalVar,
  Composite,
  Decorator,
  If,
  While,
  ForEach,
  Check,
  Call,
  Assign
};

enum class CompositeKind : std::uint8_t {
  Sequence,
  ReactiveSequence,
  MemorySequence,
  Fallback,
  ReactiveFallback,
  Parallel,
  ParallelAll,
  Pipeline,
  RoundRobin,
  Recovery,
};
enum class DecoratorKind : std::uint8_t {
  Repeat,
  Retry,
  Invert,
  ForceSuccess,
  ForceFailure,
  Timeout,
  Delay,
  Once,
  Throttle,
  KeepRunning,
};
/// The keywords as written: `reactive sequence`, `force success`.
const char* spelling(CompositeKind k);
const char* spelling(DecoratorKind k);

struct Stmt {
  StmtKind kind;
  SourceRange range;
  std::string doc;  ///< the `///` comment above it, if any

  explicit Stmt(StmtKind k) : kind(k) {}
  virtual ~Stmt() = default;
  template <typename T>
  T& as() {
    return static_cast<T&>(*this);
  }
  template <typename T>
  const T& as() const {
    return static_cast<const T&>(*this);
  }
};
using StmtPtr = std::unique_ptr<Stmt>;

/// `{ a; b; }`: a sequence of its node statements (just the node when there
/// is one). Variable declarations inside declare, they do not tick.
struct Block : Stmt {
  std::vector<StmtPtr> stmts;
  Block() : Stmt(StmtKind::Block) {}
};

/// The shared part of `const`, `var` and local `var` declarations (their
/// doc comment is on the enclosing Decl or Stmt).
struct VarDecl {
  Ident name;
  TypeRef type;
  ExprPtr init;  ///< may be null
  SourceRange range;
};

struct LocalVarStmt : Stmt {
  VarDecl var;
  const Symbol* symbol = nullptr;  // sema
  LocalVarStmt() : Stmt(StmtKind::LocalVar) {}
};
struct CompositeStmt : Stmt {
  CompositeKind composite;
  SourceRange keyword_range;
  std::vector<Arg> args;
  std::unique_ptr<Block> body;
  CompositeStmt() : Stmt(StmtKind::Composite) {}
};
struct DecoratorStmt : Stmt {
  DecoratorKind decorator;
  SourceRange keyword_range;
  std::vector<Arg> args;
  StmtPtr body;  ///< a Block or a single statement
  DecoratorStmt() : Stmt(StmtKind::Decorator) {}
};
/// `if c { } else { }`: IfThenElse. `c` is a boolean expression or a call of
/// a condition, action or tree (then its status decides).
struct IfStmt : Stmt {
  ExprPtr cond;
  std::unique_ptr<Block> then;
  StmtPtr otherwise;  ///< null, a Block, or another IfStmt (`else if`)
  IfStmt() : Stmt(StmtKind::If) {}
};
/// `while c { } else { }`: WhileDoElse. Re-checks `c` on every tick.
struct WhileStmt : Stmt {
  ExprPtr cond;
  std::unique_ptr<Block> body;
  std::unique_ptr<Block> otherwise;  ///< may be null
  WhileStmt() : Stmt(StmtKind::While) {}
};
/// `for each r: Turtle { }`: one instance of the body per live robot of the
/// type, as robots join and leave.
struct ForEachStmt : Stmt {
  Ident var;
  Ident robot_type;
  std::unique_ptr<Block> body;
  const Symbol* symbol = nullptr;  // sema: the loop variable
  ForEachStmt() : Stmt(StmtKind::ForEach) {}
};
/// `check e;`: a condition node, SUCCESS when `e` is true.
struct CheckStmt : Stmt {
  ExprPtr cond;
  CheckStmt() : Stmt(StmtKind::Check) {}
};
/// `Foo(...);` or `r1.Foo(...);`: an action, condition or sub-tree call.
struct CallStmt : Stmt {
  ExprPtr call;  ///< a CallExpr (anything else is rejected by sema with E0207)
  CallStmt() : Stmt(StmtKind::Call) {}
};
/// `x = e;`: the paper's SetBlackboard.
struct AssignStmt : Stmt {
  ExprPtr target;
  ExprPtr value;
  AssignStmt() : Stmt(StmtKind::Assign) {}
};

// ---------------------------------------------------------------- declarations

enum class DeclKind : std::uint8_t { Import, Fleet, Type, Const, Var, Action, Tree };

struct Decl {
  DeclKind kind;
  SourceRange range;
  std::string doc;

  explicit Decl(DeclKind k) : kind(k) {}
  virtual ~Decl() = default;
  template <typename T>
  T& as() {
    return static_cast<T&>(*this);
  }
  template <typename T>
  const T& as() const {
    return static_cast<const T&>(*this);
  }
};
using DeclPtr = std::unique_ptr<Decl>;

/// `import std.nav;` (a standard-library module) or `import "lib.task";`.
struct ImportDecl : Decl {
  bool is_file = false;
  std::string target;  ///< `std.nav`, or the file path as written
  SourceRange target_range;
  FileId resolved = kNoFile;  // driver: the imported file
  ImportDecl() : Decl(DeclKind::Import) {}
};

struct Setting {
  Ident key;
  ExprPtr value;
  SourceRange range;
};

enum class FleetMemberKind : std::uint8_t { Planner, RobotType, Robots, OpenRobots };
struct FleetMember {
  FleetMemberKind kind;
  std::vector<Ident> names;  ///< Planner/RobotType: one; Robots: one or more; OpenRobots: none
  Ident robot_type;          ///< Robots, OpenRobots
  std::vector<Setting> settings;
  SourceRange range;
  std::string doc;
};
struct FleetDecl : Decl {
  std::vector<FleetMember> members;
  FleetDecl() : Decl(DeclKind::Fleet) {}
};

/// `type Path;`: an opaque value type that only travels through ports.
struct TypeDecl : Decl {
  Ident name;
  TypeDecl() : Decl(DeclKind::Type) {}
};
struct ConstDecl : Decl {
  VarDecl var;
  ConstDecl() : Decl(DeclKind::Const) {}
};
/// A planner blackboard variable.
struct GlobalVarDecl : Decl {
  VarDecl var;
  GlobalVarDecl() : Decl(DeclKind::Var) {}
};

enum class PortDir : std::uint8_t { In, Out };
struct Port {
  PortDir dir = PortDir::In;
  bool explicit_dir = false;  ///< `in` was written (the formatter keeps it)
  Ident name;
  TypeRef type;
  ExprPtr default_value;  ///< may be null
  SourceRange range;
};

enum class PlacementKind : std::uint8_t { Unspecified, Planner, AnyRobot, RobotType };
/// `on planner`, `on robot`, `on Turtle`.
struct Placement {
  PlacementKind kind = PlacementKind::Unspecified;
  Ident robot_type;
  SourceRange range;
};

struct ActionDecl : Decl {
  bool is_condition = false;
  Ident name;
  std::vector<Port> ports;
  Placement placement;
  ActionDecl() : Decl(DeclKind::Action) {}
};
struct TreeDecl : Decl {
  Ident name;
  std::vector<Port> params;
  Placement placement;
  std::unique_ptr<Block> body;
  TreeDecl() : Decl(DeclKind::Tree) {}
};

struct Comment {
  SourceRange range;
  std::string text;  ///< as written, including the `//`, `///` or `/* */`
  bool is_doc = false;
};

/// One parsed .task file.
struct Module {
  FileId file = kNoFile;
  std::vector<DeclPtr> decls;
  std::vector<Comment> comments;  ///< every comment, in source order (for the formatter)
};

}  // namespace canopy::ast
