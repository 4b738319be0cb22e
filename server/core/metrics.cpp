#include "core/metrics.h"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/check.h"

namespace flatland::metrics {
namespace {
double quantile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0;
  // Linear interpolation between closest ranks (numpy's default).
  const double position = q * static_cast<double>(sorted.size() - 1);
  const size_t lower = static_cast<size_t>(std::floor(position));
  const size_t upper = std::min(lower + 1, sorted.size() - 1);
  return sorted[lower] + (position - lower) * (sorted[upper] - sorted[lower]);
}

std::string escapeLabel(const std::string& value) {
  std::string out;
  for (char c : value) {
    if (c == '\\' || c == '"') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out += c;
  }
  return out;
}

std::string formatNumber(double value) {
  if (std::isnan(value)) return "NaN";
  if (std::isinf(value)) return value > 0 ? "+Inf" : "-Inf";
  std::ostringstream os;
  os.precision(10);
  os << value;
  return os.str();
}

nlohmann::json summaryJson(const HistogramSummary& s) {
  return {{"count", s.count}, {"mean", s.mean}, {"median", s.median},
          {"p95", s.p95},     {"p99", s.p99},   {"max", s.max}};
}
}  // namespace

void Histogram::record(double value) {
  if (!std::isfinite(value)) return;
  std::lock_guard lock(mutex_);
  ++count_;
  sum_ += value;
  max_ = count_ == 1 ? value : std::max(max_, value);
  if (reservoir_.size() < kReservoirSize) {
    reservoir_.push_back(value);
  } else {
    const auto slot = std::uniform_int_distribution<int64_t>(0, count_ - 1)(rng_);
    if (slot < static_cast<int64_t>(kReservoirSize)) reservoir_[slot] = value;
  }
}

HistogramSummary Histogram::summary() const {
  std::vector<double> sorted;
  HistogramSummary s;
  {
    std::lock_guard lock(mutex_);
    sorted = reservoir_;
    s.count = count_;
    s.sum = sum_;
    s.max = max_;
  }
  std::sort(sorted.begin(), sorted.end());
  s.mean = s.count > 0 ? s.sum / s.count : 0;
  s.median = quantile(sorted, 0.5);
  s.p95 = quantile(sorted, 0.95);
  s.p99 = quantile(sorted, 0.99);
  return s;
}

Registry& Registry::global() {
  static Registry registry;
  return registry;
}

Registry::Family& Registry::family(std::string_view name, std::string_view help, const Label& label,
                                   Type type) {
  auto [it, inserted] = families_.try_emplace(std::string(name));
  Family& f = it->second;
  if (inserted) {
    f.type = type;
    f.help = std::string(help);
    f.label_key = label.key;
  }
  FLATLAND_CHECK(f.type == type, "metric '" + std::string(name) + "' registered with two types");
  FLATLAND_CHECK(f.label_key == label.key,
                 "metric '" + std::string(name) + "' registered with two label keys");
  return f;
}

Counter& Registry::counter(std::string_view name, std::string_view help, const Label& label) {
  std::lock_guard lock(mutex_);
  auto& slot = family(name, help, label, Type::kCounter).counters[label.value];
  if (!slot) slot = std::make_unique<Counter>();
  return *slot;
}

Gauge& Registry::gauge(std::string_view name, std::string_view help, const Label& label) {
  std::lock_guard lock(mutex_);
  auto& slot = family(name, help, label, Type::kGauge).gauges[label.value];
  if (!slot) slot = std::make_unique<Gauge>();
  return *slot;
}

Histogram& Registry::histogram(std::string_view name, std::string_view help, const Label& label) {
  std::lock_guard lock(mutex_);
  auto& slot = family(name, help, label, Type::kHistogram).histograms[label.value];
  if (!slot) slot = std::make_unique<Histogram>();
  return *slot;
}

std::string Registry::renderPrometheus() const {
  std::lock_guard lock(mutex_);
  std::ostringstream out;
  for (const auto& [name, f] : families_) {
    const std::string base = "flatland_" + name;
    // Explicit captures: clang before 16 cannot capture structured bindings implicitly.
    auto labels = [&f = f](const std::string& value, const std::string& extra = {}) {
      std::string l;
      if (!f.label_key.empty()) l = f.label_key + "=\"" + escapeLabel(value) + "\"";
      if (!extra.empty()) l += (l.empty() ? "" : ",") + extra;
      return l.empty() ? std::string() : "{" + l + "}";
    };
    switch (f.type) {
      case Type::kCounter:
        out << "# HELP " << base << "_total " << f.help << "\n# TYPE " << base
            << "_total counter\n";
        for (const auto& [value, c] : f.counters) {
          out << base << "_total" << labels(value) << " " << c->value() << "\n";
        }
        break;
      case Type::kGauge:
        out << "# HELP " << base << " " << f.help << "\n# TYPE " << base << " gauge\n";
        for (const auto& [value, g] : f.gauges) {
          out << base << labels(value) << " " << formatNumber(g->value()) << "\n";
        }
        break;
      case Type::kHistogram:
        out << "# HELP " << base << " " << f.help << "\n# TYPE " << base << " summary\n";
        for (const auto& [value, h] : f.histograms) {
          const HistogramSummary s = h->summary();
          out << base << labels(value, "quantile=\"0.5\"") << " " << formatNumber(s.median) << "\n"
              << base << labels(value, "quantile=\"0.95\"") << " " << formatNumber(s.p95) << "\n"
              << base << labels(value, "quantile=\"0.99\"") << " " << formatNumber(s.p99) << "\n"
              << base << "_sum" << labels(value) << " " << formatNumber(s.sum) << "\n"
              << base << "_count" << labels(value) << " " << s.count << "\n";
        }
        break;
    }
  }
  return out.str();
}

std::vector<std::pair<std::string, HistogramSummary>> Registry::histogramSummaries(
    std::string_view name) const {
  std::lock_guard lock(mutex_);
  std::vector<std::pair<std::string, HistogramSummary>> summaries;
  const auto f = families_.find(std::string(name));
  if (f == families_.end()) return summaries;
  for (const auto& [label, histogram] : f->second.histograms)
    summaries.emplace_back(label, histogram->summary());
  return summaries;
}

std::string Registry::renderJson() const {
  std::lock_guard lock(mutex_);
  nlohmann::json counters = nlohmann::json::object();
  nlohmann::json gauges = nlohmann::json::object();
  nlohmann::json histograms = nlohmann::json::object();
  for (const auto& [name, f] : families_) {
    // Unlabelled metrics are plain values; labelled ones map label value -> value.
    auto put = [&name = name, &f = f](nlohmann::json& section, const std::string& value,
                                      nlohmann::json v) {
      if (f.label_key.empty()) {
        section[name] = std::move(v);
      } else {
        section[name][value] = std::move(v);
      }
    };
    for (const auto& [value, c] : f.counters) put(counters, value, c->value());
    for (const auto& [value, g] : f.gauges) put(gauges, value, g->value());
    for (const auto& [value, h] : f.histograms) put(histograms, value, summaryJson(h->summary()));
  }
  return nlohmann::json{{"counters", counters}, {"gauges", gauges}, {"histograms", histograms}}
      .dump(2);
}

int64_t peakRssBytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<int64_t>(usage.ru_maxrss) * 1024;  // Linux reports kilobytes
}

int64_t currentRssBytes() {
  std::ifstream statm("/proc/self/statm");
  int64_t size_pages = 0, resident_pages = 0;
  statm >> size_pages >> resident_pages;
  return resident_pages * sysconf(_SC_PAGESIZE);
}

}  // namespace flatland::metrics
