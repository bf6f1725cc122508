#include "horde/questions/compiled_expression.h"

#include <muParser.h>

#include <limits>

namespace horde {

CompiledExpression::CompiledExpression() = default;
CompiledExpression::~CompiledExpression() = default;
CompiledExpression::CompiledExpression(CompiledExpression&&) noexcept = default;
CompiledExpression& CompiledExpression::operator=(CompiledExpression&&) noexcept = default;

Result<CompiledExpression> CompiledExpression::compile(const Expression& e, const HordeSpec& spec,
                                                       std::span<double> signals,
                                                       std::span<double> demon_values) {
  CompiledExpression c;
  c.kind_ = e.kind;
  const std::string where = e.where.str().empty() ? "" : e.where.str() + ": ";
  switch (e.kind) {
    case Expression::Kind::kConstant:
      c.value_ = e.value;
      return c;
    case Expression::Kind::kSignal:
      if (e.index >= signals.size())
        return Status::InvalidArgument(where + "expression \"" + e.text + "\" reads signal " +
                                       std::to_string(e.index) + ", out of range");
      c.ptr_ = &signals[e.index];
      return c;
    case Expression::Kind::kDemon:
      if (e.index >= demon_values.size())
        return Status::InvalidArgument(where + "expression \"" + e.text + "\" reads demon " +
                                       std::to_string(e.index) + ", out of range");
      c.ptr_ = &demon_values[e.index];
      return c;
    case Expression::Kind::kFormula:
      break;
  }
  c.parser_ = std::make_unique<mu::Parser>();
  try {
    for (std::size_t i : e.signals) {
      if (i >= signals.size() || i >= spec.signals.size())
        return Status::InvalidArgument(where + "formula \"" + e.text + "\" reads signal " +
                                       std::to_string(i) + ", out of range");
      c.parser_->DefineVar(spec.signals[i].name, &signals[i]);
    }
    for (std::size_t d : e.demons) {
      if (d >= demon_values.size() || d >= spec.demons.size())
        return Status::InvalidArgument(where + "formula \"" + e.text + "\" reads demon " +
                                       std::to_string(d) + ", out of range");
      c.parser_->DefineVar(spec.demons[d].name, &demon_values[d]);
    }
    c.parser_->SetExpr(e.text);
    (void)c.parser_->Eval();  // compiles the bytecode now, and reports errors here
  } catch (const mu::Parser::exception_type& ex) {
    return Status::InvalidArgument(where + "formula \"" + e.text + "\": " + ex.GetMsg());
  }
  return c;
}

double CompiledExpression::eval_formula() const {
  try {
    return parser_->Eval();
  } catch (const mu::Parser::exception_type&) {
    return std::numeric_limits<double>::quiet_NaN();
  }
}

}  // namespace horde
