#include "canopy/compiler/sema/constant_folding.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "canopy/compiler/sema/sema.h"

namespace canopy {

Constant Constant::ofBool(bool v) {
  Constant c;
  c.kind = Kind::Bool;
  c.flag = v;
  return c;
}

Constant Constant::ofInt(std::int64_t v) {
  Constant c;
  c.kind = Kind::Int;
  c.integer = v;
  return c;
}

Constant Constant::ofFloat(double v, std::string spelling) {
  Constant c;
  c.kind = Kind::Float;
  c.real = v;
  c.text = std::move(spelling);
  return c;
}

Constant Constant::ofString(std::string v) {
  Constant c;
  c.kind = Kind::String;
  c.text = std::move(v);
  return c;
}

Constant Constant::ofDuration(std::int64_t nanoseconds) {
  Constant c;
  c.kind = Kind::Duration;
  c.integer = nanoseconds;
  return c;
}

Constant Constant::ofPose(double x, double y, double yaw) {
  Constant c;
  c.kind = Kind::Pose;
  c.items = {ofFloat(x), ofFloat(y), ofFloat(yaw)};
  return c;
}

bool Constant::operator==(const Constant& o) const {
  if (kind != o.kind) return false;
  switch (kind) {
    case Kind::Bool:
      return flag == o.flag;
    case Kind::Int:
    case Kind::Duration:
      return integer == o.integer;
    case Kind::Float:
      return real == o.real;
    case Kind::String:
    case Kind::Robot:
      return text == o.text;
    case Kind::Pose:
    case Kind::Array:
      return items == o.items;
  }
  return false;
}

Constant convertConstant(Constant v, const Type& type) {
  if (type.kind != TypeKind::Float) return v;
  if (type.isArray() && v.kind == Constant::Kind::Array) {
    for (Constant& item : v.items) item = convertConstant(std::move(item), type.element());
    return v;
  }
  if (!type.isArray() && v.kind == Constant::Kind::Int) {
    return Constant::ofFloat(static_cast<double>(v.integer));
  }
  return v;
}

std::string constantText(const Constant& v) {
  switch (v.kind) {
    case Constant::Kind::Bool:
      return v.flag ? "true" : "false";
    case Constant::Kind::Int:
      return fmt::format("{}", v.integer);
    case Constant::Kind::Float: {
      if (!v.text.empty()) return v.text;
      std::string s = fmt::format("{}", v.real);
      if (s.find_first_of(".eEni") == std::string::npos) s += ".0";
      return s;
    }
    case Constant::Kind::String: {
      std::string out = "\"";
      for (char c : v.text) {
        if (c == '"' || c == '\\') out += '\\';
        out += c;
      }
      return out + "\"";
    }
    case Constant::Kind::Duration: {
      const std::int64_t ns = v.integer;
      if (ns != 0 && ns % 1000000000 == 0) return fmt::format("{}s", ns / 1000000000);
      if (ns % 1000000 == 0) return fmt::format("{}ms", ns / 1000000);
      if (ns % 1000 == 0) return fmt::format("{}us", ns / 1000);
      return fmt::format("{}ns", ns);
    }
    case Constant::Kind::Pose:
      return fmt::format("Pose2D({}, {}, {})", constantText(v.items[0]), constantText(v.items[1]),
                         constantText(v.items[2]));
    case Constant::Kind::Array: {
      std::string out = "[";
      for (std::size_t i = 0; i < v.items.size(); ++i)
        out += (i ? ", " : "") + constantText(v.items[i]);
      return out + "]";
    }
    case Constant::Kind::Robot:
      return v.text;
  }
  return {};
}

namespace {

using K = Constant::Kind;
using ast::BinaryOp;

constexpr std::int64_t kMinInt = std::numeric_limits<std::int64_t>::min();

/// Names followed through `const` initialisers: a cycle sema missed cannot exhaust the stack.
constexpr int kMaxNameDepth = 256;

bool numeric(const Constant& v) {
  return v.kind == K::Int || v.kind == K::Float;
}
double real(const Constant& v) {
  return v.kind == K::Int ? static_cast<double>(v.integer) : v.real;
}

/// The runtime's integer arithmetic (AddI ... ModI); nothing where it fails the node.
std::optional<std::int64_t> integerArithmetic(BinaryOp op, std::int64_t a, std::int64_t b) {
  std::int64_t r = 0;
  switch (op) {
    case BinaryOp::Add:
      if (__builtin_add_overflow(a, b, &r)) return std::nullopt;
      return r;
    case BinaryOp::Sub:
      if (__builtin_sub_overflow(a, b, &r)) return std::nullopt;
      return r;
    case BinaryOp::Mul:
      if (__builtin_mul_overflow(a, b, &r)) return std::nullopt;
      return r;
    case BinaryOp::Div:
      if (b == 0 || (a == kMinInt && b == -1)) return std::nullopt;
      return a / b;
    case BinaryOp::Mod:
      if (b == 0) return std::nullopt;
      return b == -1 ? 0 : a % b;
    default:
      return std::nullopt;
  }
}

/// The runtime's float arithmetic (AddF ... ModF); nothing where it fails the node.
std::optional<double> floatArithmetic(BinaryOp op, double a, double b) {
  switch (op) {
    case BinaryOp::Add:
      return a + b;
    case BinaryOp::Sub:
      return a - b;
    case BinaryOp::Mul:
      return a * b;
    case BinaryOp::Div:
      if (b == 0.0) return std::nullopt;
      return a / b;
    case BinaryOp::Mod:
      if (b == 0.0) return std::nullopt;
      return std::fmod(a, b);
    default:
      return std::nullopt;
  }
}

bool isComparison(BinaryOp op) {
  return op == BinaryOp::Lt || op == BinaryOp::Le || op == BinaryOp::Gt || op == BinaryOp::Ge ||
         op == BinaryOp::Eq || op == BinaryOp::Ne;
}

template <class T>
Constant compare(BinaryOp op, const T& a, const T& b) {
  switch (op) {
    case BinaryOp::Lt:
      return Constant::ofBool(a < b);
    case BinaryOp::Le:
      return Constant::ofBool(a <= b);
    case BinaryOp::Gt:
      return Constant::ofBool(a > b);
    case BinaryOp::Ge:
      return Constant::ofBool(a >= b);
    case BinaryOp::Eq:
      return Constant::ofBool(a == b);
    default:
      return Constant::ofBool(a != b);
  }
}

std::optional<Constant> foldComparison(BinaryOp op, const Constant& l, const Constant& r) {
  if (l.kind == K::Int && r.kind == K::Int) return compare(op, l.integer, r.integer);
  if (numeric(l) && numeric(r)) return compare(op, real(l), real(r));
  if (l.kind != r.kind) return std::nullopt;
  switch (l.kind) {
    case K::Duration:
      return compare(op, l.integer, r.integer);
    case K::String:
      return compare(op, l.text, r.text);
    case K::Bool:
    case K::Pose:
      if (op != BinaryOp::Eq && op != BinaryOp::Ne) return std::nullopt;
      return Constant::ofBool((l == r) == (op == BinaryOp::Eq));
    default:
      return std::nullopt;
  }
}

std::optional<Constant> foldBinary(BinaryOp op, const Constant& l, const Constant& r) {
  if (op == BinaryOp::And || op == BinaryOp::Or) {
    if (l.kind != K::Bool || r.kind != K::Bool) return std::nullopt;
    return Constant::ofBool(op == BinaryOp::And ? l.flag && r.flag : l.flag || r.flag);
  }
  if (isComparison(op)) return foldComparison(op, l, r);
  if (l.kind == K::Int && r.kind == K::Int) {
    if (auto v = integerArithmetic(op, l.integer, r.integer)) return Constant::ofInt(*v);
    return std::nullopt;
  }
  if (numeric(l) && numeric(r)) {
    if (auto v = floatArithmetic(op, real(l), real(r))) return Constant::ofFloat(*v);
    return std::nullopt;
  }
  // Durations are nanoseconds: added to durations, scaled and divided by ints, as integers.
  // Scaling by a float has no exact result, so it stays to the runtime.
  const bool durations = l.kind == K::Duration && r.kind == K::Duration;
  const bool scaled = (l.kind == K::Duration && r.kind == K::Int && op == BinaryOp::Mul) ||
                      (l.kind == K::Int && r.kind == K::Duration && op == BinaryOp::Mul) ||
                      (l.kind == K::Duration && r.kind == K::Int && op == BinaryOp::Div);
  if ((durations && (op == BinaryOp::Add || op == BinaryOp::Sub)) || scaled) {
    if (auto v = integerArithmetic(op, l.integer, r.integer)) return Constant::ofDuration(*v);
    return std::nullopt;
  }
  if (l.kind == K::String && r.kind == K::String && op == BinaryOp::Add) {
    return Constant::ofString(l.text + r.text);
  }
  return std::nullopt;
}

std::optional<Constant> foldUnary(ast::UnaryOp op, const Constant& v) {
  if (op == ast::UnaryOp::Not) {
    if (v.kind != K::Bool) return std::nullopt;
    return Constant::ofBool(!v.flag);
  }
  if (v.kind == K::Float) return Constant::ofFloat(-v.real);
  if ((v.kind == K::Int || v.kind == K::Duration) && v.integer != kMinInt) {
    Constant out = v;
    out.integer = -v.integer;
    return out;
  }
  return std::nullopt;
}

std::optional<Constant> foldBuiltin(const std::string& f, const Type& result,
                                    std::vector<Constant> args) {
  if (f == "Pose2D" && args.size() == 3) {
    if (!numeric(args[0]) || !numeric(args[1]) || !numeric(args[2])) return std::nullopt;
    return Constant::ofPose(real(args[0]), real(args[1]), real(args[2]));
  }
  if (f == "len" && args.size() == 1) {
    if (args[0].kind == K::String)
      return Constant::ofInt(static_cast<std::int64_t>(args[0].text.size()));
    if (args[0].kind == K::Array)
      return Constant::ofInt(static_cast<std::int64_t>(args[0].items.size()));
    return std::nullopt;
  }
  const bool floats = result.kind == TypeKind::Float;
  for (const Constant& a : args) {
    if (!numeric(a)) return std::nullopt;
  }
  if (f == "abs" && args.size() == 1) {
    if (floats) return Constant::ofFloat(std::fabs(real(args[0])));
    if (args[0].integer == kMinInt) return std::nullopt;
    return Constant::ofInt(args[0].integer < 0 ? -args[0].integer : args[0].integer);
  }
  if ((f == "min" || f == "max") && args.size() == 2) {
    if (floats) {
      const double a = real(args[0]), b = real(args[1]);
      return Constant::ofFloat(f == "min" ? std::fmin(a, b) : std::fmax(a, b));
    }
    const std::int64_t a = args[0].integer, b = args[1].integer;
    return Constant::ofInt(f == "min" ? std::min(a, b) : std::max(a, b));
  }
  return std::nullopt;
}

class ConstantFolder {
 public:
  explicit ConstantFolder(const NameConstants& names) : names_(names) {}

  std::optional<Constant> fold(const ast::Expr& e) {
    std::optional<Constant> v = foldUnconverted(e);
    if (!v) return std::nullopt;
    return convertConstant(std::move(*v), e.type);
  }

 private:
  std::optional<Constant> foldUnconverted(const ast::Expr& e) {
    switch (e.kind) {
      case ast::ExprKind::Int:
        return Constant::ofInt(e.as<ast::IntLit>().value);
      case ast::ExprKind::Float: {
        const auto& f = e.as<ast::FloatLit>();
        return Constant::ofFloat(f.value, f.spelling);
      }
      case ast::ExprKind::Duration:
        return Constant::ofDuration(e.as<ast::DurationLit>().nanoseconds);
      case ast::ExprKind::String:
        return Constant::ofString(e.as<ast::StringLit>().value);
      case ast::ExprKind::Bool:
        return Constant::ofBool(e.as<ast::BoolLit>().value);
      case ast::ExprKind::Name:
        return foldName(e.as<ast::NameExpr>());
      case ast::ExprKind::Unary: {
        const auto& u = e.as<ast::UnaryExpr>();
        std::optional<Constant> v = fold(*u.operand);
        return v ? foldUnary(u.op, *v) : std::nullopt;
      }
      case ast::ExprKind::Binary: {
        const auto& b = e.as<ast::BinaryExpr>();
        std::optional<Constant> l = fold(*b.lhs);
        std::optional<Constant> r = l ? fold(*b.rhs) : std::nullopt;
        return r ? foldBinary(b.op, *l, *r) : std::nullopt;
      }
      case ast::ExprKind::Member: {
        const auto& m = e.as<ast::MemberExpr>();
        std::optional<Constant> base = fold(*m.base);
        if (!base || base->kind != K::Pose) return std::nullopt;
        const std::string& f = m.member.name;
        if (f == "x") return base->items[0];
        if (f == "y") return base->items[1];
        if (f == "yaw") return base->items[2];
        return std::nullopt;
      }
      case ast::ExprKind::Index: {
        const auto& x = e.as<ast::IndexExpr>();
        std::optional<Constant> base = fold(*x.base);
        std::optional<Constant> index = base ? fold(*x.index) : std::nullopt;
        if (!index || base->kind != K::Array || index->kind != K::Int) return std::nullopt;
        if (index->integer < 0 || static_cast<std::size_t>(index->integer) >= base->items.size()) {
          return std::nullopt;
        }
        return base->items[static_cast<std::size_t>(index->integer)];
      }
      case ast::ExprKind::Array: {
        Constant out;
        out.kind = K::Array;
        for (const ast::ExprPtr& el : e.as<ast::ArrayLit>().elements) {
          std::optional<Constant> v = fold(*el);
          if (!v) return std::nullopt;
          out.items.push_back(std::move(*v));
        }
        return out;
      }
      case ast::ExprKind::Call: {
        const auto& c = e.as<ast::CallExpr>();
        if (!c.target || c.target->kind != SymbolKind::Builtin) return std::nullopt;
        std::vector<Constant> args;
        for (const ast::Arg& a : c.args) {
          std::optional<Constant> v = fold(*a.value);
          if (!v) return std::nullopt;
          args.push_back(std::move(*v));
        }
        return foldBuiltin(c.target->name, c.type, std::move(args));
      }
      default:
        return std::nullopt;
    }
  }

  std::optional<Constant> foldName(const ast::NameExpr& n) {
    if (names_) return names_(n);
    const Symbol* s = n.symbol;
    if (!s) return std::nullopt;
    if (s->kind == SymbolKind::Robot) {
      Constant robot;
      robot.kind = K::Robot;
      robot.text = s->name;
      return robot;
    }
    if (s->kind != SymbolKind::Const || !s->var || !s->var->init) return std::nullopt;
    if (depth_ >= kMaxNameDepth) return std::nullopt;
    ++depth_;
    std::optional<Constant> v = fold(*s->var->init);
    --depth_;
    return v;
  }

  const NameConstants& names_;
  int depth_ = 0;
};

}  // namespace

std::optional<Constant> foldConstant(const ast::Expr& e, const NameConstants& names) {
  return ConstantFolder(names).fold(e);
}

}  // namespace canopy
