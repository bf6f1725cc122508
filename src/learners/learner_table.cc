#include "learners/learner_table.h"

#include <string_view>

#include "horde/learners/abtd.h"
#include "horde/learners/etd_lambda.h"
#include "horde/learners/etd_lambda_beta.h"
#include "horde/learners/expected_sarsa.h"
#include "horde/learners/gq_lambda.h"
#include "horde/learners/greedy_abq.h"
#include "horde/learners/greedy_gq_lambda.h"
#include "horde/learners/gtd2_lambda.h"
#include "horde/learners/gtd_lambda.h"
#include "horde/learners/htd_lambda.h"
#include "horde/learners/proximal_gtd2_lambda.h"
#include "horde/learners/proximal_gtd_lambda.h"
#include "horde/learners/ptd_lambda.h"
#include "horde/learners/q_learning.h"
#include "horde/learners/sarsa_lambda.h"
#include "horde/learners/td_lambda.h"
#include "horde/learners/tdrc.h"
#include "horde/learners/tree_backup_lambda.h"
#include "horde/learners/true_online_gtd_lambda.h"
#include "horde/learners/true_online_td_lambda.h"
#include "horde/learners/vtrace_lambda.h"
#include "horde/learners/watkins_q_lambda.h"
#include "horde/traces/dense_trace.h"
#include "horde/traces/sparse_trace.h"

namespace horde {
namespace {

// A learner with a trace, built with the trace kind the spec asks for.
template <template <typename, typename> class Learner, typename Real>
std::unique_ptr<PredictionLearner<Real>> make_prediction(const LearnerSpec& spec,
                                                         std::size_t n_features,
                                                         std::size_t n_demons) {
  if (spec.trace.kind == TraceOptions::Kind::kDense)
    return std::make_unique<Learner<Real, DenseTrace>>(n_features, n_demons, spec.params,
                                                       spec.trace);
  return std::make_unique<Learner<Real, SparseTrace>>(n_features, n_demons, spec.params,
                                                      spec.trace);
}

template <template <typename, typename> class Learner, typename Real>
std::unique_ptr<ControlLearner<Real>> make_control(const LearnerSpec& spec, std::size_t n_features,
                                                   std::size_t n_actions) {
  if (spec.trace.kind == TraceOptions::Kind::kDense)
    return std::make_unique<Learner<Real, DenseTrace>>(n_features, n_actions, spec.params,
                                                       spec.trace);
  return std::make_unique<Learner<Real, SparseTrace>>(n_features, n_actions, spec.params,
                                                      spec.trace);
}

// A one-step control learner: no trace.
template <template <typename> class Learner, typename Real>
std::unique_ptr<ControlLearner<Real>> make_one_step_control(const LearnerSpec& spec,
                                                            std::size_t n_features,
                                                            std::size_t n_actions) {
  return std::make_unique<Learner<Real>>(n_features, n_actions, spec.params);
}

template <template <typename, typename> class Learner>
constexpr LearnerFactories prediction() {
  return {.prediction_float = &make_prediction<Learner, float>,
          .prediction_double = &make_prediction<Learner, double>};
}

template <template <typename, typename> class Learner>
constexpr LearnerFactories control() {
  return {.control_float = &make_control<Learner, float>,
          .control_double = &make_control<Learner, double>};
}

template <template <typename> class Learner>
constexpr LearnerFactories one_step_control() {
  return {.control_float = &make_one_step_control<Learner, float>,
          .control_double = &make_one_step_control<Learner, double>};
}

// The LearnerParams fields each learner reads, in the order messages list them.
constexpr std::string_view kAlpha[] = {"alpha"};
constexpr std::string_view kAlphaH[] = {"alpha", "alpha_h"};
constexpr std::string_view kETDB[] = {"alpha", "beta"};
constexpr std::string_view kABTD[] = {"alpha", "zeta", "psi0", "psi_max"};
constexpr std::string_view kVTrace[] = {"alpha", "rho_bar", "c_bar"};
constexpr std::string_view kTDRC[] = {"alpha", "alpha_h", "tdrc_beta"};
constexpr std::string_view kExpectedSarsa[] = {"alpha", "epsilon"};

// {name, aliases, title, source, uses, control, has_h, needs_pi_mu}, factories.
// needs_pi_mu: the learner reads pi(A_t|S_t) and b(A_t|S_t), not only rho_t
// (gq also pi(.|S_{t+1})).
constexpr LearnerRow kLearners[] = {
    // The core prediction learners.
    {{"td", "", "off-policy TD(lambda)", "Sutton & Barto 2018 s12.9; Rafiee 2018 ch. 2", kAlpha,
      false, false, false},
     prediction<TDLambda>()},
    {{"gtd", "tdc", "GTD(lambda) = TDC(lambda)",
      "Sutton et al. 2009; Maei 2011; Rafiee 2018 eq. 5.1", kAlphaH, false, true, false},
     prediction<GTDLambda>()},
    // The other prediction learners of the thesis (Rafiee 2018, chapter 5).
    {{"gtd2", "", "GTD2(lambda)", "Sutton et al. 2009; Maei 2011; Rafiee 2018 eq. 5.2", kAlphaH,
      false, true, false},
     prediction<GTD2Lambda>()},
    {{"htd", "", "HTD(lambda), hybrid TD",
      "Hackman 2012; White & White 2016; Rafiee 2018 eq. 5.3 (sign corrected)", kAlphaH, false,
      true, false},
     prediction<HTDLambda>()},
    {{"pgtd", "", "proximal GTD(lambda)",
      "Mahadevan et al. 2014; Liu et al. 2015; Rafiee 2018 eq. 5.4", kAlphaH, false, true, false},
     prediction<ProximalGTDLambda>()},
    {{"pgtd2", "", "proximal GTD2(lambda)",
      "Mahadevan et al. 2014; Liu et al. 2015; Rafiee 2018 eq. 5.5", kAlphaH, false, true, false},
     prediction<ProximalGTD2Lambda>()},
    {{"etd", "", "emphatic TD(lambda)", "Sutton, Mahmood & White 2016; Rafiee 2018 eq. 5.6", kAlpha,
      false, false, false},
     prediction<ETDLambda>()},
    {{"etdb", "", "ETD(lambda, beta)", "Hallak et al. 2016; Rafiee 2018 eq. 5.7", kETDB, false,
      false, false},
     prediction<ETDLambdaBeta>()},
    {{"abtd", "", "ABTD(zeta)", "Mahmood, Yu & Sutton 2017; Rafiee 2018 eq. 5.8", kABTD, false,
      false, true},
     prediction<ABTD>()},
    {{"ptd", "", "PTD(lambda), provisional TD",
      "Sutton, Mahmood, Precup & van Hasselt 2014; Rafiee 2018 eq. 5.9", kAlpha, false, true,
      false},
     prediction<PTDLambda>()},
    // Tree Backup, V-trace, true online TD and GTD, TDRC.
    {{"tb", "tree-backup", "Tree Backup(lambda)",
      "Precup, Sutton & Singh 2000; Ghiassian et al. 2018 arXiv:1811.02597", kAlpha, false, false,
      true},
     prediction<TreeBackupLambda>()},
    {{"vtrace", "v-trace", "V-trace(lambda)",
      "Espeholt et al. 2018 s4.1; Ghiassian et al. 2018 arXiv:1811.02597", kVTrace, false, false,
      true},
     prediction<VTraceLambda>()},
    {{"totd", "true-online-td", "true online TD(lambda)",
      "van Seijen & Sutton 2014; van Seijen et al. 2016 JMLR; van Hasselt, Mahmood & Sutton 2014",
      kAlpha, false, false, false},
     prediction<TrueOnlineTDLambda>()},
    {{"togtd", "true-online-gtd", "true online GTD(lambda)",
      "van Hasselt, Mahmood & Sutton 2014 (UAI)", kAlphaH, false, true, false},
     prediction<TrueOnlineGTDLambda>()},
    // TDRC needs alpha_h * tdrc_beta < 1, which validate() checks.
    {{"tdrc", "", "TDRC: TD with regularized corrections",
      "Ghiassian, Patterson, Garg, Gupta, White & White 2020 (ICML)", kTDRC, false, true, false},
     prediction<TDRC>()},
    // The control learners (action values).
    {{"gq", "gq-lambda", "GQ(lambda)", "Sutton et al. 2011 s4; Maei & Sutton 2010", kAlphaH, true,
      true, true},
     control<GQLambda>()},
    {{"greedy-gq", "greedy-gq-lambda", "Greedy-GQ(lambda)",
      "Maei et al. 2010; Rafiee 2018 eq. 5.10 with (h.e) in the correction", kAlphaH, true, true,
      true},
     control<GreedyGQLambda>()},
    {{"q", "q-learning", "Q-learning", "Watkins 1989; Rafiee 2018 eq. 2.4", kAlpha, true, false,
      false},
     one_step_control<QLearning>()},
    {{"watkins-q", "watkins-q-lambda", "Watkins's Q(lambda)",
      "Watkins 1989; Sutton & Barto 1998 s7.6, 2018 s12.10", kAlpha, true, false, false},
     control<WatkinsQLambda>()},
    {{"greedy-abq", "greedy-abq-zeta", "Greedy-ABQ(zeta)",
      "Mahmood, Yu & Sutton 2017; Rafiee 2018 eq. 5.11", kABTD, true, false, true},
     control<GreedyABQ>()},
    {{"sarsa", "sarsa-lambda", "Sarsa(lambda)",
      "Rummery & Niranjan 1994; Sutton & Barto 2018 s12.7", kAlpha, true, false, false},
     control<SarsaLambda>()},
    {{"expected-sarsa", "", "Expected Sarsa (epsilon-greedy target)",
      "van Seijen et al. 2009; Sutton & Barto 2018 s6.6", kExpectedSarsa, true, false, false},
     one_step_control<ExpectedSarsa>()},
};

}  // namespace

std::span<const LearnerRow> learner_table() { return kLearners; }

// (Checked by a test, not a static_assert: under -fsanitize=undefined g++ 12
// does not fold comparisons of function addresses with nullptr.)
bool learner_table_is_consistent() {
  bool control_seen = false;
  for (const LearnerRow& r : kLearners) {
    const bool is_prediction =
        r.make.prediction_float != nullptr && r.make.prediction_double != nullptr;
    const bool is_control = r.make.control_float != nullptr && r.make.control_double != nullptr;
    if (is_prediction == is_control || is_control != r.info.control) return false;
    if (control_seen && !is_control) return false;
    control_seen = control_seen || is_control;
  }
  return true;
}

const LearnerRow* learner_row(std::string_view name) {
  for (const LearnerRow& r : kLearners)
    if (r.info.name == name) return &r;
  return nullptr;
}

}  // namespace horde
