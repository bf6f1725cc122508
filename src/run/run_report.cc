#include "horde/run/run_report.h"

#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>

#include "report/scripts.h"
#include "report/process.h"

namespace horde::cli {
namespace {

std::string csv_quote(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

Status write_file(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::trunc | std::ios::binary);
  out << text;
  if (!out) return Status::IOError(path + ": cannot write");
  return Status::Ok();
}

}  // namespace

double nrmse(const ReturnStats& r) {
  if (r.count < 2) return std::numeric_limits<double>::quiet_NaN();
  const double var = r.mean_return_sq - r.mean_return * r.mean_return;
  if (!(var > 1e-12 * std::max(1.0, r.mean_return_sq)))
    return std::numeric_limits<double>::quiet_NaN();
  return std::sqrt(r.mse / var);
}

GroupErrors::GroupErrors(const Horde& horde) {
  // The demons of one engine unit (same features, policy, gamma, lambda and
  // learner: "ir0_in_8 .. bump_in_8") are a group; demons alone in their
  // unit are grouped by the file entry that made them.
  const HordeSpec& spec = horde.spec();
  std::vector<std::size_t> unit_of(spec.demons.size(), kNone);
  std::vector<std::size_t> unit_size;
  for (const UnitInfo& u : horde.units()) {
    for (std::size_t d : u.demons) unit_of[d] = unit_size.size();
    unit_size.push_back(u.demons.size());
  }
  std::map<std::pair<long, long>, std::size_t> index;
  std::vector<std::size_t> first, last, size;  // per group
  group_of_.assign(spec.demons.size(), 0);
  for (std::size_t d = 0; d < spec.demons.size(); ++d) {
    const SourceLocation& w = spec.demons[d].where;
    std::pair<long, long> key;
    if (unit_of[d] != kNone && unit_size[unit_of[d]] > 1)
      key = {-1, static_cast<long>(unit_of[d])};
    else if (w.line > 0)
      key = {w.line, w.column};
    else
      key = {-2, static_cast<long>(d)};
    auto [it, fresh] = index.try_emplace(key, first.size());
    if (fresh) {
      first.push_back(d);
      last.push_back(d);
      size.push_back(0);
    }
    const std::size_t g = it->second;
    last[g] = d;
    ++size[g];
    group_of_[d] = g;
  }
  for (std::size_t g = 0; g < first.size(); ++g) {
    const std::string& name = spec.demons[first[g]].name;
    labels_.push_back(size[g] == 1 ? name
                                   : fmt::format("{} .. {} ({} demons)", name,
                                                 spec.demons[last[g]].name, size[g]));
  }
  const std::size_t n = spec.demons.size();
  count_.assign(n, 0.0);
  sse_.assign(n, 0.0);
  sum_g_.assign(n, 0.0);
  sum_g2_.assign(n, 0.0);
  csv_ = "step,group,label,returns,rmse,nrmse\n";
}

void GroupErrors::sample(const Horde& horde, std::uint64_t step, bool record) {
  const std::size_t ng = labels_.size();
  // Scratch per group, sized once: sampling runs inside the step loop.
  std::vector<double>& returns = g_returns_;
  std::vector<double>& rmse = g_rmse_;
  std::vector<double>& nr = g_nrmse_;
  std::vector<std::size_t>& n_rmse = g_n_rmse_;
  std::vector<std::size_t>& n_nr = g_n_nrmse_;
  returns.assign(ng, 0.0);
  rmse.assign(ng, 0.0);
  nr.assign(ng, 0.0);
  n_rmse.assign(ng, 0);
  n_nr.assign(ng, 0);
  for (std::size_t d = 0; d < group_of_.size(); ++d) {
    const ReturnStats& r = horde.return_stats(d);
    const double c = static_cast<double>(r.count);
    const double sse = r.mse * c, sg = r.mean_return * c, sg2 = r.mean_return_sq * c;
    const double dc = c - count_[d];
    const double dsse = sse - sse_[d], dg = sg - sum_g_[d], dg2 = sg2 - sum_g2_[d];
    count_[d] = c, sse_[d] = sse, sum_g_[d] = sg, sum_g2_[d] = sg2;
    const std::size_t g = group_of_[d];
    returns[g] += dc;
    if (dc < 1.0 || horde.frozen(d)) continue;
    const double mse = std::max(0.0, dsse / dc);
    rmse[g] += std::sqrt(mse);
    ++n_rmse[g];
    const double mean = dg / dc, var = dg2 / dc - mean * mean;
    if (dc >= 2.0 && var > 1e-12 * std::max(1.0, dg2 / dc)) {
      nr[g] += std::sqrt(mse / var);
      ++n_nr[g];
    }
  }
  if (!record) return;
  for (std::size_t g = 0; g < ng; ++g) {
    if (returns[g] == 0.0) continue;
    csv_ += fmt::format("{},{},{},{:.0f},{:.6g},{}\n", step, g, csv_quote(labels_[g]), returns[g],
                        n_rmse[g] ? rmse[g] / static_cast<double>(n_rmse[g]) : 0.0,
                        n_nr[g] ? fmt::format("{:.6g}", nr[g] / static_cast<double>(n_nr[g]))
                                : std::string());
  }
}

std::string GroupErrors::csv() const { return csv_; }

Result<std::string> write_report(const ReportInputs& in, const Horde& horde,
                                 const GroupErrors& groups) {
  std::error_code ec;
  std::filesystem::create_directories(in.dir, ec);
  if (ec) return Status::IOError(fmt::format("{}: cannot create: {}", in.dir, ec.message()));
  const std::filesystem::path dir(in.dir);
  const HordeSpec& spec = horde.spec();

  std::string demons = "demon,group,kind,learner,returns,rmse,nrmse,mean_return,std_return,"
                       "mean_prediction,bias,frozen_at\n";
  for (std::size_t d = 0; d < spec.demons.size(); ++d) {
    const ReturnStats& r = horde.return_stats(d);
    const double var = r.mean_return_sq - r.mean_return * r.mean_return;
    const double nr = nrmse(r);
    demons += fmt::format(
        "{},{},{},{},{},{:.6g},{},{:.6g},{:.6g},{:.6g},{:.6g},{}\n", spec.demons[d].name,
        groups.group_of(d),
        spec.demons[d].kind == DemonSpec::Kind::kControl ? "control" : "prediction",
        spec.demons[d].learner.algorithm, r.count, std::sqrt(r.mse),
        std::isfinite(nr) ? fmt::format("{:.6g}", nr) : std::string(), r.mean_return,
        std::sqrt(std::max(0.0, var)), r.mean_prediction, r.mean_error,
        horde.frozen(d) ? std::to_string(horde.frozen_at(d)) : std::string());
  }
  std::string group_labels = "group,label,demons\n";
  {
    std::vector<std::size_t> sizes(groups.n_groups(), 0);
    for (std::size_t d = 0; d < spec.demons.size(); ++d) ++sizes[groups.group_of(d)];
    for (std::size_t g = 0; g < groups.n_groups(); ++g)
      group_labels += fmt::format("{},{},{}\n", g, csv_quote(groups.label(g)), sizes[g]);
  }
  std::string plotted = "demon\n";
  for (const std::string& p : in.plotted) plotted += p + "\n";
  for (auto [name, text] : {std::pair<const char*, const std::string*>{"demons.csv", &demons},
                            {"groups.csv", &group_labels},
                            {"group_errors.csv", nullptr},
                            {"plotted.csv", &plotted},
                            {"run.json", &in.run_json}}) {
    const std::string body = text != nullptr ? *text : groups.csv();
    if (Status s = write_file((dir / name).string(), body); !s.ok()) return s;
  }

  // The plots and report.md, by the embedded script.
  const std::optional<std::string_view> script = report_script("report.py");
  const std::string script_path = (dir / ".report.py").string();
  if (Status s = write_file(script_path, std::string(script.value_or(""))); !s.ok()) return s;
  const std::string cmd = fmt::format(
      "{} {} --dir {} --title {} --predictions {} --returns {} > {} 2>&1", sh_quote(python_interpreter()),
      sh_quote(script_path), sh_quote(in.dir), sh_quote(in.title), sh_quote(in.predictions_csv),
      sh_quote(in.returns_csv), sh_quote((dir / ".report.log").string()));
  const int rc = std::system(cmd.c_str());
  std::filesystem::remove(script_path, ec);
  if (rc == 0) {
    std::filesystem::remove(dir / ".report.log", ec);
    return std::string();
  }
  // No plots: report.md from the tables alone.
  std::string log;
  {
    std::ifstream l(dir / ".report.log");
    std::getline(l, log, '\0');
  }
  std::string md = fmt::format("# {}\n\nThe plots could not be made ({} failed: see "
                               ".report.log). The numbers are in demons.csv (every demon's "
                               "error) and group_errors.csv (each group's error over time).\n",
                               in.title, python_interpreter());
  if (Status s = write_file((dir / "report.md").string(), md); !s.ok()) return s;
  return fmt::format("the report has no plots: {} {} failed (see {}): {}", python_interpreter(), "report.py",
                     (dir / ".report.log").string(), log.substr(0, 300));
}

}  // namespace horde::cli
