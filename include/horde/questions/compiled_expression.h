// An Expression of the spec made ready to evaluate every step: constants and
// plain references are read directly; only real formulas run muParser, whose
// bytecode is compiled once here and bound to the engine's signal and
// demon-value arrays by address.
#ifndef HORDE_QUESTIONS_COMPILED_EXPRESSION_H_
#define HORDE_QUESTIONS_COMPILED_EXPRESSION_H_

#include <memory>
#include <span>
#include <string>

#include "horde/questions/horde_spec.h"
#include "horde/util/status.h"

namespace mu {
class Parser;
}

namespace horde {

class CompiledExpression {
 public:
  CompiledExpression();
  ~CompiledExpression();
  CompiledExpression(CompiledExpression&&) noexcept;
  CompiledExpression& operator=(CompiledExpression&&) noexcept;

  // Binds `e` to signals[i] and demon_values[d]; both arrays must outlive
  // this object and never move. InvalidArgument when the formula does not
  // compile (the spec loader normally caught that) or reads an index out of
  // range.
  static Result<CompiledExpression> compile(const Expression& e, const HordeSpec& spec,
                                            std::span<double> signals,
                                            std::span<double> demon_values);

  // The value now. A formula that muParser cannot evaluate gives NaN, which
  // the caller treats as a non-finite quantity (never passed to a learner).
  double eval() const {
    switch (kind_) {
      case Expression::Kind::kConstant:
        return value_;
      case Expression::Kind::kSignal:
      case Expression::Kind::kDemon:
        return *ptr_;
      case Expression::Kind::kFormula:
        break;
    }
    return eval_formula();
  }
  bool constant() const { return kind_ == Expression::Kind::kConstant; }
  double constant_value() const { return value_; }

 private:
  double eval_formula() const;
  Expression::Kind kind_ = Expression::Kind::kConstant;
  double value_ = 0.0;
  const double* ptr_ = nullptr;
  std::unique_ptr<mu::Parser> parser_;
};

}  // namespace horde

#endif  // HORDE_QUESTIONS_COMPILED_EXPRESSION_H_
