// DIR/report/ of a campaign: report.md and SVG figures written here (no plotting program: the
// figures are a few hundred shapes each, and a campaign on a compute node may have no gnuplot).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "scv/hil/campaign.hpp"

namespace scv::hil {

namespace {

namespace fs = std::filesystem;

constexpr double kW = 640, kH = 400, kL = 70, kR = 20, kT = 40, kB = 55;  // canvas and margins, px
const char* const kColors[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2"};

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

std::string px(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", v);
  return b;
}

std::string xmlEscape(const std::string& s) {
  std::string o;
  for (char ch : s) {
    if (ch == '<') {
      o += "&lt;";
    } else if (ch == '>') {
      o += "&gt;";
    } else if (ch == '&') {
      o += "&amp;";
    } else if (ch == '"') {
      o += "&quot;";
    } else {
      o += ch;
    }
  }
  return o;
}

std::string fileName(std::string s) {
  for (char& ch : s)
    if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '_' && ch != '-') ch = '_';
  return s;
}

struct Axis {
  double lo = 0, hi = 1;
  void fit(const std::vector<double>& v) {
    if (v.empty()) return;
    lo = *std::min_element(v.begin(), v.end());
    hi = *std::max_element(v.begin(), v.end());
    if (hi <= lo) {
      const double d = lo == 0 ? 1.0 : std::abs(lo) * 0.1;
      lo -= d;
      hi += d;
    }
  }
};

class Svg {
 public:
  Svg(const std::string& title, const std::string& xlabel, const std::string& ylabel, Axis x, Axis y,
      bool numeric_ticks = true)
      : x_(x), y_(y) {
    o_ << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << kW << "\" height=\"" << kH
       << "\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
       << "<text x=\"" << kW / 2 << "\" y=\"22\" text-anchor=\"middle\" font-size=\"14\">" << xmlEscape(title)
       << "</text>\n<text x=\"" << kW / 2 << "\" y=\"" << kH - 12 << "\" text-anchor=\"middle\">" << xmlEscape(xlabel)
       << "</text>\n<text x=\"16\" y=\"" << kH / 2 << "\" text-anchor=\"middle\" transform=\"rotate(-90 16 " << kH / 2
       << ")\">" << xmlEscape(ylabel) << "</text>\n<rect x=\"" << kL << "\" y=\"" << kT << "\" width=\"" << kW - kL - kR
       << "\" height=\"" << kH - kT - kB << "\" fill=\"none\" stroke=\"black\"/>\n";
    for (int i = 0; i <= (numeric_ticks ? 4 : -1); ++i) {
      const double fx = x_.lo + (x_.hi - x_.lo) * i / 4, fy = y_.lo + (y_.hi - y_.lo) * i / 4;
      o_ << "<text x=\"" << px(X(fx)) << "\" y=\"" << kH - kB + 16 << "\" text-anchor=\"middle\">" << num(fx)
         << "</text>\n<text x=\"" << kL - 6 << "\" y=\"" << px(Y(fy) + 4) << "\" text-anchor=\"end\">" << num(fy)
         << "</text>\n";
    }
  }
  double X(double v) const { return kL + (v - x_.lo) / (x_.hi - x_.lo) * (kW - kL - kR); }
  double Y(double v) const { return kH - kB - (v - y_.lo) / (y_.hi - y_.lo) * (kH - kT - kB); }
  std::ostringstream& out() { return o_; }
  void legend(int k, const std::string& label, const std::string& color) {
    o_ << "<rect x=\"" << kW - kR - 150 << "\" y=\"" << kT + 8 + 16 * k << "\" width=\"10\" height=\"10\" fill=\""
       << color << "\"/><text x=\"" << kW - kR - 135 << "\" y=\"" << kT + 17 + 16 * k << "\">" << xmlEscape(label)
       << "</text>\n";
  }
  void write(const std::string& path) {
    o_ << "</svg>\n";
    std::ofstream(path) << o_.str();
  }

 private:
  Axis x_, y_;
  std::ostringstream o_;
};

std::optional<double> parseDouble(const std::string& s) {
  try {
    std::size_t pos = 0;
    const double v = std::stod(s, &pos);
    if (pos == s.size() && std::isfinite(v)) return v;
  } catch (const std::exception&) {
  }
  return std::nullopt;
}

std::string param(const CampaignRun& r, const std::string& key) {
  for (const auto& [k, v] : r.params)
    if (k == key) return v;
  return "";
}

// Nearest-rank quantile of sorted v.
double quantile(const std::vector<double>& v, double q) {
  const std::size_t k = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
  return v[std::min(v.size() - 1, k == 0 ? 0 : k - 1)];
}

}  // namespace

void writeCampaignReport(const Campaign& c, const std::vector<CampaignRun>& runs, const std::vector<CampaignRow>& rows,
                         const std::string& out_dir, const std::string& bin) {
  const fs::path dir = fs::path(out_dir) / "report";
  std::error_code ec;
  fs::create_directories(dir, ec);
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().extension() == ".svg") fs::remove(e.path(), ec);
  const auto& names = campaignMetricNames();
  std::map<long, const CampaignRun*> by_index;
  for (const auto& r : runs) by_index[r.index] = &r;

  // parameter keys: grid keys then random keys (the run's order); the controller key groups
  std::vector<std::string> keys;
  if (!runs.empty())
    for (const auto& [k, v] : runs[0].params) keys.push_back(k);
  const bool by_controller = !c.group_by.empty();
  std::vector<std::string> groups;
  for (const auto& row : rows) {
    const std::string g = by_controller ? param(*by_index[row.index], c.group_by) : "all";
    if (std::find(groups.begin(), groups.end(), g) == groups.end()) groups.push_back(g);
  }

  std::ostringstream md;
  long completed = 0, passed = 0;
  for (const auto& r : rows) {
    completed += r.status == "completed";
    passed += r.pass;
  }
  const auto [lo, hi] = wilsonInterval(passed, static_cast<long>(rows.size()));
  md << "# Campaign report: " << c.file << "\n\n"
     << "Base scenario `" << c.base << "`, runner `" << c.runner << "`, seed " << c.seed << ".\n\n"
     << "| runs | done | completed | failed | passed | pass rate | 95 % Wilson interval "
        "|\n|---|---|---|---|---|---|---|\n"
     << "| " << runs.size() << " | " << rows.size() << " | " << completed << " | " << rows.size() - completed << " | "
     << passed << " | " << (rows.empty() ? std::string("n/a") : num(100.0 * passed / rows.size()) + " %") << " | ["
     << num(100 * lo) << " %, " << num(100 * hi) << " %] |\n\n";
  if (!c.pass.empty()) {
    md << "Pass criteria (all must hold, on a completed run):";
    for (const auto& p : c.pass) md << " `" << p.metric << (p.is_max ? " <= " : " >= ") << num(p.bound) << "`";
    md << ".\n\n";
  }
  if (by_controller && groups.size() > 1) {
    md << "| " << c.group_by << " | done | passed | pass rate | 95 % Wilson interval | " << c.worst_by
       << ": n | median | p95 | max |\n"
       << "|---|---|---|---|---|---|---|---|---|\n";
    for (const auto& g : groups) {
      long n = 0, k = 0;
      std::vector<double> v;
      for (const auto& r : rows)
        if (param(*by_index[r.index], c.group_by) == g) {
          ++n;
          k += r.pass;
          if (auto it = r.metrics.find(c.worst_by); it != r.metrics.end() && it->second) v.push_back(*it->second);
        }
      std::sort(v.begin(), v.end());
      const auto [glo, ghi] = wilsonInterval(k, n);
      md << "| " << g << " | " << n << " | " << k << " | " << num(100.0 * k / n) << " % | [" << num(100 * glo) << " %, "
         << num(100 * ghi) << " %] | " << v.size() << " | " << (v.empty() ? "" : num(quantile(v, 0.5))) << " | "
         << (v.empty() ? "" : num(quantile(v, 0.95))) << " | " << (v.empty() ? "" : num(v.back())) << " |\n";
    }
    md << "\n";
  }

  md << "## Metric quantiles\n\nOver the runs where the metric is not null (nearest rank).\n\n"
     << "| metric | n | min | p05 | median | p95 | max |\n|---|---|---|---|---|---|---|\n";
  std::vector<std::string> figures;
  for (const auto& n : names) {
    std::map<std::string, std::vector<double>> per_group;
    std::vector<double> all;
    for (const auto& r : rows)
      if (auto it = r.metrics.find(n); it != r.metrics.end() && it->second) {
        all.push_back(*it->second);
        per_group[by_controller ? param(*by_index[r.index], c.group_by) : "all"].push_back(*it->second);
      }
    if (all.empty()) {
      md << "| " << n << " | 0 | | | | | |\n";
      continue;
    }
    std::sort(all.begin(), all.end());
    md << "| " << n << " | " << all.size() << " | " << num(all.front()) << " | " << num(quantile(all, 0.05)) << " | "
       << num(quantile(all, 0.5)) << " | " << num(quantile(all, 0.95)) << " | " << num(all.back()) << " |\n";

    // histogram (20 bins over the whole range; one colour per controller)
    constexpr int kBins = 20;
    Axis xa;
    xa.fit(all);
    std::map<std::string, std::vector<int>> counts;
    int peak = 1;
    for (const auto& [g, v] : per_group) {
      auto& h = counts[g];
      h.assign(kBins, 0);
      for (double x : v) {
        const int b = std::clamp(static_cast<int>((x - xa.lo) / (xa.hi - xa.lo) * kBins), 0, kBins - 1);
        peak = std::max(peak, ++h[static_cast<std::size_t>(b)]);
      }
    }
    Axis ya{0, static_cast<double>(peak)};
    Svg svg("histogram of " + n, n, "runs", xa, ya);
    const double bw = (xa.hi - xa.lo) / kBins;
    int gi = 0;
    for (const auto& g : groups) {
      if (!counts.count(g)) continue;
      const std::string color = kColors[gi % 7];
      const double sub = bw / static_cast<double>(per_group.size());
      for (int b = 0; b < kBins; ++b) {
        const int cnt = counts[g][static_cast<std::size_t>(b)];
        if (cnt == 0) continue;
        const double x0 = xa.lo + b * bw + gi * sub;
        svg.out() << "<rect x=\"" << px(svg.X(x0)) << "\" y=\"" << px(svg.Y(cnt)) << "\" width=\""
                  << px(std::max(1.0, svg.X(x0 + sub) - svg.X(x0))) << "\" height=\"" << px(svg.Y(0) - svg.Y(cnt))
                  << "\" fill=\"" << color << "\"/>\n";
      }
      if (by_controller) svg.legend(gi, g, color);
      ++gi;
    }
    const std::string f = "hist_" + fileName(n) + ".svg";
    svg.write((dir / f).string());
    figures.push_back(f);
  }

  // each criterion's metric (and worst_by) against each numeric parameter: pass green, fail red
  std::vector<std::string> plotted;
  for (const auto& p : c.pass)
    if (std::find(plotted.begin(), plotted.end(), p.metric) == plotted.end()) plotted.push_back(p.metric);
  if (std::find(plotted.begin(), plotted.end(), c.worst_by) == plotted.end()) plotted.push_back(c.worst_by);
  for (const auto& key : keys) {
    for (const auto& n : plotted) {
      std::vector<double> xs, ys;
      std::vector<bool> ok;
      for (const auto& r : rows) {
        const auto x = parseDouble(param(*by_index[r.index], key));
        auto it = r.metrics.find(n);
        if (!x || it == r.metrics.end() || !it->second) continue;
        xs.push_back(*x);
        ys.push_back(*it->second);
        ok.push_back(r.pass);
      }
      if (xs.empty()) continue;
      Axis xa, ya;
      xa.fit(xs);
      ya.fit(ys);
      Svg svg(n + " against " + key, key, n, xa, ya);
      for (std::size_t i = 0; i < xs.size(); ++i)
        svg.out() << "<circle cx=\"" << px(svg.X(xs[i])) << "\" cy=\"" << px(svg.Y(ys[i])) << "\" r=\"3\" fill=\""
                  << (ok[i] ? "#2ca02c" : "#d62728") << "\" fill-opacity=\"0.6\"/>\n";
      svg.legend(0, "pass", "#2ca02c");
      svg.legend(1, "fail", "#d62728");
      const std::string f = "scatter_" + fileName(n) + "_vs_" + fileName(key) + ".svg";
      svg.write((dir / f).string());
      figures.push_back(f);
    }
  }

  // pass/fail map of a 2-D grid: one cell per grid point, its pass fraction over the samples
  if (c.grid.size() == 2) {
    const auto& [kx, vx] = c.grid[0];
    const auto& [ky, vy] = c.grid[1];
    std::map<std::pair<std::string, std::string>, std::pair<int, int>> cell;  // passed, done
    for (const auto& r : rows) {
      auto& e = cell[{param(*by_index[r.index], kx), param(*by_index[r.index], ky)}];
      e.first += r.pass;
      ++e.second;
    }
    Axis xa{0, static_cast<double>(vx.size())}, ya{0, static_cast<double>(vy.size())};
    Svg svg("pass fraction over the grid", kx, ky, xa, ya, false);  // categories: labelled in the cells
    for (std::size_t i = 0; i < vx.size(); ++i)
      for (std::size_t j = 0; j < vy.size(); ++j) {
        const auto it = cell.find({vx[i], vy[j]});
        const double x0 = svg.X(static_cast<double>(i)), x1 = svg.X(static_cast<double>(i + 1));
        const double y0 = svg.Y(static_cast<double>(j + 1)), y1 = svg.Y(static_cast<double>(j));
        std::string fill = "#dddddd", label = "not run";
        if (it != cell.end()) {
          const double f = static_cast<double>(it->second.first) / it->second.second;
          char col[16];
          std::snprintf(col, sizeof col, "#%02x%02x40", static_cast<int>(215 * (1 - f) + 40 * f),
                        static_cast<int>(40 * (1 - f) + 160 * f));
          fill = col;
          label = std::to_string(it->second.first) + "/" + std::to_string(it->second.second);
        }
        svg.out() << "<rect x=\"" << px(x0) << "\" y=\"" << px(y0) << "\" width=\"" << px(x1 - x0) << "\" height=\""
                  << px(y1 - y0) << "\" fill=\"" << fill << "\" stroke=\"white\"/>\n<text x=\"" << px((x0 + x1) / 2)
                  << "\" y=\"" << px((y0 + y1) / 2 + 4) << "\" text-anchor=\"middle\">" << label << "</text>\n"
                  << "<text x=\"" << px((x0 + x1) / 2) << "\" y=\"" << px(kH - kB + 16) << "\" text-anchor=\"middle\">"
                  << (j == 0 ? xmlEscape(vx[i]) : "") << "</text>\n";
        if (i == 0)
          svg.out() << "<text x=\"" << px(x0 + 4) << "\" y=\"" << px(y0 + 14) << "\">" << xmlEscape(ky) << "="
                    << xmlEscape(vy[j]) << "</text>\n";
      }
    svg.write((dir / "passmap.svg").string());
    figures.push_back("passmap.svg");
  }

  // worst runs by worst_by's margin to its criterion (not completed / null: worst of all)
  const CampaignPass* crit = nullptr;
  for (const auto& p : c.pass)
    if (p.metric == c.worst_by) crit = &p;
  auto margin = [&](const CampaignRow& r) {
    auto it = r.metrics.find(c.worst_by);
    if (r.status != "completed" || it == r.metrics.end() || !it->second)
      return -std::numeric_limits<double>::infinity();
    const double v = *it->second;
    if (!crit) return -v;
    return crit->is_max ? crit->bound - v : v - crit->bound;
  };
  std::vector<const CampaignRow*> order;
  for (const auto& r : rows) order.push_back(&r);
  std::stable_sort(order.begin(), order.end(),
                   [&](const CampaignRow* a, const CampaignRow* b) { return margin(*a) < margin(*b); });
  if (order.size() > static_cast<std::size_t>(c.worst_count)) order.resize(static_cast<std::size_t>(c.worst_count));
  md << "\n## Worst runs\n\nBy `" << c.worst_by << "`"
     << (crit ? std::string(", its margin to the criterion `") + (crit->is_max ? "<= " : ">= ") + num(crit->bound) + "`"
              : std::string(", largest first"))
     << " (a run that did not complete, or a null value, first). Each command reproduces the run "
     << "outside the campaign.\n\n";
  for (const CampaignRow* r : order) {
    const CampaignRun& run = *by_index[r->index];
    auto it = r->metrics.find(c.worst_by);
    md << "### run " << r->index << ": " << c.worst_by << " = "
       << (it != r->metrics.end() && it->second ? formatNumber(*it->second) : std::string("null")) << ", " << r->status
       << ", " << (r->pass ? "pass" : "fail") << "\n\n";
    for (const auto& [k, v] : run.params) md << "- `" << k << "` = " << v << "\n";
    md << "\n```sh\n" << campaignReproCommand(c, run, bin, "repro-" + std::to_string(r->index)) << "\n```\n\n";
  }

  md << "## Figures\n\n";
  for (const auto& f : figures) md << "- [" << f << "](" << f << ")\n";
  std::ofstream((dir / "report.md").string()) << md.str();
}

}  // namespace scv::hil
