#include "cli/learn.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "horde/learners/registry.h"
#include "horde/streams/transition_log.h"

namespace horde::cli {
namespace {

// The registry names parameters by their LearnerParams fields; on the
// command line the user typed flags, so say "--alpha-h" for "alpha_h".
std::string flag_names(std::string message) {
  static const std::pair<const char*, const char*> kFlags[] = {
      {"parameters alpha_h", "parameters --alpha-h (alpha_h = eta * alpha)"},
      {"parameter alpha_h", "parameter --alpha-h (alpha_h = eta * alpha)"},
      {"parameter alpha ", "parameter --alpha "},
      {"parameter beta ", "parameter --beta "},
      {"parameter zeta ", "parameter --zeta "},
      {"parameter psi0 ", "parameter --psi0 "},
      {"parameter psi_max", "parameter --psi-max"},
      {"parameter rho_bar", "parameter --rho-bar"},
      {"parameter c_bar", "parameter --c-bar"},
      {"and tdrc_beta", "and --tdrc-beta"},
      {"parameter tdrc_beta", "parameter --tdrc-beta"},
  };
  for (const auto& [field, flag] : kFlags) {
    const std::size_t at = message.find(field);
    if (at != std::string::npos) message.replace(at, std::string_view(field).size(), flag);
  }
  return message;
}

// Whether two sparse vectors hold the same (index, value) pairs, in any order.
bool same_features(SparseView a, SparseView b) {
  if (a.size() != b.size()) return false;
  std::vector<std::pair<FeatureIndex, double>> pa, pb;
  for (std::size_t j = 0; j < a.size(); ++j) pa.emplace_back(a.indices[j], a.value(j));
  for (std::size_t j = 0; j < b.size(); ++j) pb.emplace_back(b.indices[j], b.value(j));
  std::sort(pa.begin(), pa.end());
  std::sort(pb.begin(), pb.end());
  return pa == pb;
}

constexpr std::string_view kCommand = "learn";

// Weights beyond this magnitude (or non-finite) stop the run as diverged.
constexpr double kDivergenceLimit = 1e12;

// A LearnerParams field that `learn` sets from one flag of its own. alpha_h is
// not here: it comes from --eta or --alpha-h (see resolve_params).
struct ParamFlag {
  std::string_view field;  // as LearnerInfo::uses names it
  std::string_view flag;
  double LearnerParams::*member;
  bool has_default;
  double default_value;
  std::string_view help;
};

constexpr ParamFlag kParamFlags[] = {
    {"alpha", "--alpha", &LearnerParams::alpha, false, 0.0, "step size alpha of the weights w"},
    {"beta", "--beta", &LearnerParams::beta, false, 0.0,
     "ETD(lambda, beta): decay beta of the follow-on trace, in [0, 1]"},
    {"zeta", "--zeta", &LearnerParams::zeta, false, 0.0, "ABTD: trace parameter zeta in [0, 1]"},
    {"psi0", "--psi0", &LearnerParams::psi0, false, 0.0,
     "ABTD: psi_0 = 1 / max_{s,a} max(pi, mu), > 0"},
    {"psi_max", "--psi-max", &LearnerParams::psi_max, false, 0.0,
     "ABTD: psi_max = 1 / min_{s,a} max(pi, mu), >= psi0"},
    {"rho_bar", "--rho-bar", &LearnerParams::rho_bar, true, 1.0,
     "V-trace: truncation rho-bar of rho_t in the update (default 1)"},
    {"c_bar", "--c-bar", &LearnerParams::c_bar, true, 1.0,
     "V-trace: truncation c-bar of rho_t in the trace (default 1)"},
    {"tdrc_beta", "--tdrc-beta", &LearnerParams::tdrc_beta, true, 1.0,
     "TDRC: regularisation beta of h (default 1)"},
};
constexpr std::size_t kNumParamFlags = std::size(kParamFlags);

// The flags a learner reads, as --help and messages list them.
std::string describe_uses(const LearnerInfo& info) {
  std::string out;
  for (const std::string_view field : info.uses) {
    std::string flag;
    if (field == "alpha_h") {
      flag = "--eta or --alpha-h";
    } else {
      for (const ParamFlag& p : kParamFlags)
        if (p.field == field) flag = std::string(p.flag);
      if (flag.empty()) flag = fmt::format("(parameter {})", field);
    }
    out += (out.empty() ? "" : ", ") + flag;
  }
  return out.empty() ? "no parameters" : out;
}

std::string algorithm_names(bool control) {
  std::string names;
  for (const LearnerInfo& info : learners())
    if (info.control == control) names += fmt::format("{}{}", names.empty() ? "" : ", ", info.name);
  return names;
}

// The help footer: every prediction learner in the registry.
std::string algorithms_help() {
  auto label = [](const LearnerInfo& info) {
    std::string name(info.name);
    if (!info.aliases.empty()) name += fmt::format(" ({})", info.aliases);
    return name;
  };
  std::size_t width = 0;
  for (const LearnerInfo& info : learners())
    if (!info.control) width = std::max(width, label(info).size() + 2);
  std::string out = "Algorithms (--algorithm):\n";
  for (const LearnerInfo& info : learners()) {
    if (info.control) continue;
    out += fmt::format("  {:<{}}{}\n  {:<{}}uses {}{}\n", label(info), width, info.title, "", width,
                       describe_uses(info),
                       info.needs_pi_mu ? "; needs \"pi\" and \"mu\" in the log" : "");
  }
  if (const std::string control = algorithm_names(true); !control.empty())
    out += fmt::format("Control learners ({}) learn action values and are not accepted here.\n",
                       control);
  out +=
      "\nThe log format is docs/transition-log.md. Output: one JSON object\n"
      "{\"algorithm\", \"steps\", \"w\", \"h\" (learners with second weights)} on stdout.\n"
      "Exit codes: 0 success, 2 bad command line or bad input, 3 diverged\n"
      "(|w| > 1e12 or non-finite), 1 internal error.";
  return out;
}

// Everything the command line says, bound to CLI11 options.
struct LearnFlags {
  std::string input;
  std::string algorithm;
  std::array<double, kNumParamFlags> params{};
  std::array<CLI::Option*, kNumParamFlags> param_opts{};
  double eta = 0.0, alpha_h = 0.0, lambda = 0.0;
  CLI::Option *eta_opt = nullptr, *alpha_h_opt = nullptr, *lambda_opt = nullptr;
  std::int64_t features = 0;
  CLI::Option* features_opt = nullptr;
  std::string w0;
  CLI::Option* w0_opt = nullptr;
  std::string trace = "sparse";
  double trace_threshold = TraceOptions{}.threshold;
  std::int64_t trace_max_entries = static_cast<std::int64_t>(TraceOptions{}.max_entries);
};

Status finite_flag(std::string_view flag, double v) {
  if (std::isfinite(v)) return Status::Ok();
  return Status::InvalidArgument(fmt::format("{} = {}: expected a finite number", flag, v));
}

// Fills spec->params from the flags the chosen learner reads, and rejects
// flags it does not read.
Status resolve_params(const LearnFlags& f, const LearnerInfo& info, LearnerSpec* spec) {
  const std::string uses = describe_uses(info);
  // Every field the learner reads must be one `learn` can set.
  for (const std::string_view field : info.uses) {
    bool known = field == "alpha_h";
    for (const ParamFlag& p : kParamFlags) known = known || p.field == field;
    if (!known)
      return Status::InvalidArgument(fmt::format(
          "algorithm {} reads parameter {}, which horde learn has no flag for", info.name, field));
  }
  for (std::size_t k = 0; k < kNumParamFlags; ++k) {
    const ParamFlag& p = kParamFlags[k];
    const bool given = f.param_opts[k]->count() > 0;
    if (!uses_param(info, p.field)) {
      if (given)
        return Status::InvalidArgument(fmt::format(
            "{} is not a parameter of algorithm {} (it uses {})", p.flag, info.name, uses));
      continue;
    }
    if (given) {
      if (Status s = finite_flag(p.flag, f.params[k]); !s.ok()) return s;
      spec->params.*p.member = f.params[k];
    } else if (p.has_default) {
      spec->params.*p.member = p.default_value;
    } else {
      return Status::InvalidArgument(
          fmt::format("algorithm {} needs {} (it uses {})", info.name, p.flag, uses));
    }
  }
  const bool eta = f.eta_opt->count() > 0, alpha_h = f.alpha_h_opt->count() > 0;
  if (!uses_param(info, "alpha_h")) {
    if (eta || alpha_h)
      return Status::InvalidArgument(
          fmt::format("{} is not a parameter of algorithm {} (it has no second weights h; it "
                      "uses {})",
                      eta ? "--eta" : "--alpha-h", info.name, uses));
    return Status::Ok();
  }
  if (eta && alpha_h)
    return Status::InvalidArgument(
        "give either --eta (alpha_h = eta * alpha) or --alpha-h, not both");
  if (!eta && !alpha_h)
    return Status::InvalidArgument(fmt::format(
        "algorithm {} needs the step size of h: give --eta (alpha_h = eta * alpha) or --alpha-h",
        info.name));
  if (eta) {
    if (Status s = finite_flag("--eta", f.eta); !s.ok()) return s;
    if (f.eta < 0.0)
      return Status::InvalidArgument(
          fmt::format("--eta = {} is out of range: expected a number >= 0", f.eta));
    spec->params.alpha_h = f.eta * spec->params.alpha;
  } else {
    if (Status s = finite_flag("--alpha-h", f.alpha_h); !s.ok()) return s;
    spec->params.alpha_h = f.alpha_h;
  }
  return Status::Ok();
}

// Parses --w0 "v1,v2,...".
Status parse_w0(const std::string& text, std::vector<double>* out) {
  std::size_t start = 0;
  for (std::size_t k = 0;; ++k) {
    const std::size_t comma = text.find(',', start);
    std::string item = text.substr(start, comma == std::string::npos ? comma : comma - start);
    const std::size_t b = item.find_first_not_of(" \t");
    const std::size_t e = item.find_last_not_of(" \t");
    item = b == std::string::npos ? "" : item.substr(b, e - b + 1);
    char* end = nullptr;
    const double v = item.empty() ? 0.0 : std::strtod(item.c_str(), &end);
    if (item.empty() || end != item.c_str() + item.size())
      return Status::InvalidArgument(
          fmt::format("--w0: value {} ('{}') is not a number; expected v1,v2,...", k + 1, item));
    if (!std::isfinite(v))
      return Status::InvalidArgument(
          fmt::format("--w0: value {} ('{}') is not a finite number", k + 1, item));
    out->push_back(v);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return Status::Ok();
}

// Refuses a feature count whose weights could not fit in this machine's
// memory, before allocating them (an allocation that large would be killed).
Status check_memory(std::size_t n_features, const LearnerInfo& info, const TraceOptions& trace) {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  if (pages <= 0 || page <= 0) return Status::Ok();
  const double physical = static_cast<double>(pages) * static_cast<double>(page);
  const double vectors =
      (info.has_h ? 2.0 : 1.0) + (trace.kind == TraceOptions::Kind::kDense ? 1.0 : 0.0);
  const double needed = static_cast<double>(n_features) * sizeof(double) * vectors;
  if (needed < physical) return Status::Ok();
  return Status::InvalidArgument(fmt::format(
      "{} features need {:.1f} GiB of weights, more than this machine's {:.1f} GiB of memory",
      n_features, needed / (1 << 30), physical / (1 << 30)));
}

// The most features `learn` infers from a log's largest index; a count above
// it must be given with --features. 2^24 features are 128 MiB of double
// weights; a log of a few lines naming feature 134,217,727 would otherwise
// allocate gigabytes for two features (docs/robustness.md).
constexpr std::size_t kMaxInferredFeatures = std::size_t{1} << 24;

// Refuses an inferred feature count above kMaxInferredFeatures, naming the
// line of the largest index and how many distinct features the log names.
Status check_inferred_features(const TransitionLog& log, std::string_view input) {
  if (log.extent() <= kMaxInferredFeatures) return Status::Ok();
  std::size_t line = 0;
  std::string_view field;
  std::vector<FeatureIndex> seen;
  for (std::size_t t = 0; t < log.size(); ++t) {
    const LoggedStep& s = log.step(t);
    for (const auto& [name, v] :
         {std::pair<std::string_view, const LoggedVector*>{"x", &s.x}, {"xp", &s.xp}})
      for (FeatureIndex i : log.view(*v).indices) {
        seen.push_back(i);
        if (static_cast<std::size_t>(i) + 1 == log.extent() && line == 0) {
          line = s.line;
          field = name;
        }
      }
  }
  std::sort(seen.begin(), seen.end());
  const auto distinct =
      static_cast<std::size_t>(std::unique(seen.begin(), seen.end()) - seen.begin());
  return Status::InvalidArgument(fmt::format(
      "{}:{}: field \"{}\": feature index {} would make {} features (one more than the largest "
      "index), more than {} without --features, for {} distinct features in the log; pass "
      "--features {} to learn with that many, or number the features densely",
      input, line, field, log.extent() - 1, log.extent(), kMaxInferredFeatures, distinct,
      log.extent()));
}

int run_learn(const LearnFlags& f) {
  auto fail = [](const Status& s) {
    print_error(kCommand, s.message());
    return exit_code_for(s);
  };
  const LearnerInfo* info = find_learner(f.algorithm);
  if (info == nullptr)
    return fail(Status::InvalidArgument(
        fmt::format("--algorithm: unknown algorithm '{}': expected one of {}", f.algorithm,
                    algorithm_names(false))));
  if (info->control)
    return fail(Status::InvalidArgument(fmt::format(
        "--algorithm: {} is a control learner (it learns action values); horde learn trains "
        "prediction learners: one of {}",
        info->name, algorithm_names(false))));

  LearnerSpec spec;
  spec.algorithm = std::string(info->name);
  if (Status s = resolve_params(f, *info, &spec); !s.ok()) return fail(s);
  if (f.lambda_opt->count() > 0 && !(f.lambda >= 0.0 && f.lambda <= 1.0))
    return fail(Status::InvalidArgument(
        fmt::format("--lambda = {} is out of range: expected a number in [0, 1]", f.lambda)));
  spec.trace.kind = f.trace == "dense" ? TraceOptions::Kind::kDense : TraceOptions::Kind::kSparse;
  spec.trace.threshold = f.trace_threshold;
  if (f.trace_max_entries < 1)
    return fail(Status::InvalidArgument(fmt::format(
        "--trace-max-entries = {} is out of range: expected at least 1", f.trace_max_entries)));
  spec.trace.max_entries = static_cast<std::size_t>(f.trace_max_entries);
  if (Status s = validate(spec); !s.ok())
    return fail(Status::InvalidArgument(flag_names(s.message())));

  std::vector<double> w0;
  if (f.w0_opt->count() > 0)
    if (Status s = parse_w0(f.w0, &w0); !s.ok()) return fail(s);
  constexpr std::int64_t kMaxFeatures = std::int64_t{1} << 32;
  if (f.features_opt->count() > 0 && (f.features < 1 || f.features > kMaxFeatures))
    return fail(Status::InvalidArgument(
        fmt::format("--features = {} is out of range: expected an integer in [1, {}]", f.features,
                    kMaxFeatures)));

  Result<std::unique_ptr<Input>> input = Input::open(f.input);
  if (!input.ok()) return fail(input.status());
  TransitionLogOptions options;
  options.n_features = f.features_opt->count() > 0 ? static_cast<std::size_t>(f.features) : 0;
  options.require_pi_mu = info->needs_pi_mu;
  options.algorithm = info->name;
  options.lambda = f.lambda;
  Result<TransitionLog> read =
      read_transition_log(input.value()->stream(), input.value()->name(), options);
  if (!read.ok()) return fail(read.status());
  const TransitionLog& log = read.value();

  if (options.n_features == 0)
    if (Status s = check_inferred_features(log, input.value()->name()); !s.ok()) return fail(s);
  std::size_t n_features = options.n_features != 0 ? options.n_features : log.extent();
  if (n_features == 0)
    return fail(Status::InvalidArgument(fmt::format(
        "{}: the log lists no feature index, so the number of features is unknown: pass "
        "--features",
        input.value()->name())));
  if (!w0.empty() && w0.size() != n_features)
    return fail(Status::InvalidArgument(
        fmt::format("--w0 has {} values but there are {} features ({})", w0.size(), n_features,
                    options.n_features != 0 ? "--features"
                                            : "one more than the largest index in the log; pass "
                                              "--features to say otherwise")));
  if (Status s = check_memory(n_features, *info, spec.trace); !s.ok()) return fail(s);

  Result<std::unique_ptr<PredictionLearner<double>>> made =
      make_prediction_learner<double>(spec, n_features, 1);
  if (!made.ok()) return fail(made.status());
  PredictionLearner<double>& learner = *made.value();
  if (!w0.empty()) learner.w().set_demon(0, std::span<const double>(w0));

  // gamma_t is the previous line's gamma_{t+1}; 0 on the first line, so a
  // line after a termination starts a new episode with fresh traces.
  double gamma_t = 0.0;
  const bool needs_chain = info->name == "totd" || info->name == "togtd";
  for (std::size_t t = 0; t < log.size(); ++t) {
    const LoggedStep& s = log.step(t);
    if (gamma_t == 0.0) learner.reset_traces();
    // The true online learners carry w_{t-1}.x_t from the previous line, so
    // inside an episode each line must start where the previous one ended.
    if (needs_chain && gamma_t != 0.0 &&
        !same_features(log.view(s.x), log.view(log.step(t - 1).xp)))
      return fail(Status::InvalidArgument(fmt::format(
          "{}:{}: field \"x\": differs from the previous line's \"xp\"; {} needs a chained log "
          "(each line's x is the previous line's xp until gamma = 0 ends the episode)",
          input.value()->name(), s.line, info->name)));
    const Transition tr{.x_t = log.view(s.x),
                        .x_tp1 = log.view(s.xp),
                        .gamma_t = gamma_t,
                        .gamma_tp1 = s.gamma,
                        .lambda = s.lambda,
                        .rho_t = s.rho,
                        .pi_t = s.pi,
                        .mu_t = s.mu,
                        .interest = s.interest};
    learner.update(tr, s.r, s.z);
    const double m = learner.max_abs_touched(tr);
    if (!(m <= kDivergenceLimit))
      return fail(Status::Diverged(fmt::format(
          "{}:{}: diverged at step {}: a weight reached |w| = {:.6g}, beyond 1e12; no weights "
          "printed",
          input.value()->name(), s.line, t + 1, m)));
    gamma_t = s.gamma;
  }

  nlohmann::ordered_json out;
  out["algorithm"] = info->name;
  out["steps"] = log.size();
  std::vector<double> w(n_features);
  learner.w().copy_demon(0, std::span<double>(w));
  out["w"] = w;
  if (learner.has_h()) {
    std::vector<double> h(n_features);
    learner.copy_h(h);
    out["h"] = h;
  }
  std::cout << out.dump() << "\n";
  std::cout.flush();
  if (!std::cout) {
    print_error(kCommand, "cannot write the result to stdout");
    return kExitInternal;
  }
  return kExitOk;
}

}  // namespace

Subcommand add_learn_command(CLI::App& app) {
  auto flags = std::make_shared<LearnFlags>();
  LearnFlags& f = *flags;
  CLI::App* cmd = app.add_subcommand(
      "learn", "Learn one demon's weights offline from a transition log (JSON Lines)");
  cmd->add_option("input", f.input, "the transition log (docs/transition-log.md), or - for stdin")
      ->required();
  cmd->add_option("--algorithm", f.algorithm, "the learner, by registry name (see below)")
      ->required();
  for (std::size_t k = 0; k < kNumParamFlags; ++k)
    f.param_opts[k] = cmd->add_option(std::string(kParamFlags[k].flag), f.params[k],
                                      std::string(kParamFlags[k].help));
  f.eta_opt = cmd->add_option("--eta", f.eta,
                              "step size of h as a multiple of alpha: alpha_h = "
                              "eta * alpha (or give --alpha-h)");
  f.alpha_h_opt = cmd->add_option("--alpha-h", f.alpha_h, "step size alpha_h of h (or give --eta)");
  f.lambda_opt = cmd->add_option("--lambda", f.lambda,
                                 "trace-decay lambda in [0, 1] (default 0); a line's \"lambda\" "
                                 "overrides it");
  f.features_opt = cmd->add_option("--features", f.features,
                                   "number of features (default: one more than the largest "
                                   "index in the log)");
  f.w0_opt =
      cmd->add_option("--w0", f.w0, "initial weights v1,v2,... (one per feature; default 0)");
  cmd->add_option("--trace", f.trace, "trace storage: sparse (bounded) or dense (exact)")
      ->check(CLI::IsMember({"sparse", "dense"}));
  cmd->add_option("--trace-threshold", f.trace_threshold,
                  "sparse trace: drop entries below this magnitude (default 1e-8)");
  cmd->add_option("--trace-max-entries", f.trace_max_entries,
                  "sparse trace: keep at most this many entries (default 2^20)");
  cmd->footer(algorithms_help());
  return Subcommand{cmd, [flags] { return run_learn(*flags); }};
}

}  // namespace horde::cli
