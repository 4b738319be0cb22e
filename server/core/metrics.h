// Metrics: counters, gauges and histograms with one optional label, rendered as Prometheus
// text (GET /metrics) and as the JSON of `flatland-server --headless --report FILE`.
//
//   auto& t = registry.histogram("stage_duration_ms", "Time per pipeline stage", {"stage", "vo"});
//   { ScopedTimer timer(t); runVisualOdometry(); }
//
// All methods are thread-safe. Metric objects live as long as their Registry, so references
// returned by it may be cached.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <string>
#include <string_view>
#include <vector>

namespace flatland::metrics {

// The histogram of per-stage wall time the pipeline records and the WebSocket Stats report.
inline constexpr const char* kStageMetric = "stage_duration_ms";

struct Label {
  std::string key;    // e.g. "stage"; empty for an unlabelled metric
  std::string value;  // e.g. "visual_odometry"
};

class Counter {
 public:
  void increment(int64_t by = 1) { value_.fetch_add(by, std::memory_order_relaxed); }
  int64_t value() const { return value_.load(std::memory_order_relaxed); }

 private:
  std::atomic<int64_t> value_{0};
};

class Gauge {
 public:
  void set(double value) { value_.store(value, std::memory_order_relaxed); }
  double value() const { return value_.load(std::memory_order_relaxed); }

 private:
  std::atomic<double> value_{0};
};

struct HistogramSummary {
  int64_t count = 0;
  double sum = 0, mean = 0, median = 0, p95 = 0, p99 = 0, max = 0;
};

// Exact quantiles up to kReservoirSize samples, then a uniform (seeded) reservoir sample;
// count, sum and max stay exact.
class Histogram {
 public:
  static constexpr size_t kReservoirSize = 1 << 16;
  void record(double value);
  HistogramSummary summary() const;

 private:
  mutable std::mutex mutex_;
  std::vector<double> reservoir_;
  std::mt19937_64 rng_{0x5eed};
  int64_t count_ = 0;
  double sum_ = 0, max_ = 0;
};

class Registry {
 public:
  // The process-wide registry used by the server; tests may make their own.
  static Registry& global();

  Counter& counter(std::string_view name, std::string_view help, const Label& label = {});
  Gauge& gauge(std::string_view name, std::string_view help, const Label& label = {});
  Histogram& histogram(std::string_view name, std::string_view help, const Label& label = {});

  // Prometheus text exposition format 0.0.4; names are prefixed "flatland_", counters get
  // "_total", histograms are rendered as summaries (quantiles 0.5, 0.95, 0.99).
  std::string renderPrometheus() const;
  // {"counters": {name: value | {label: value}}, "gauges": ..., "histograms": {name:
  //  {count, mean, median, p95, p99, max} | {label: {...}}}}
  std::string renderJson() const;
  // The summaries of histogram `name` by label value (empty when there is no such histogram).
  std::vector<std::pair<std::string, HistogramSummary>> histogramSummaries(
      std::string_view name) const;

 private:
  enum class Type { kCounter, kGauge, kHistogram };
  struct Family {
    Type type;
    std::string help;
    std::string label_key;
    std::map<std::string, std::unique_ptr<Counter>> counters;
    std::map<std::string, std::unique_ptr<Gauge>> gauges;
    std::map<std::string, std::unique_ptr<Histogram>> histograms;
  };
  Family& family(std::string_view name, std::string_view help, const Label& label, Type type);

  mutable std::mutex mutex_;
  std::map<std::string, Family> families_;
};

// Records the elapsed wall time in milliseconds into a histogram when it goes out of scope.
class ScopedTimer {
 public:
  explicit ScopedTimer(Histogram& histogram)
      : histogram_(histogram), start_(std::chrono::steady_clock::now()) {}
  ~ScopedTimer() { histogram_.record(elapsedMs()); }
  ScopedTimer(const ScopedTimer&) = delete;
  ScopedTimer& operator=(const ScopedTimer&) = delete;

  double elapsedMs() const {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_)
        .count();
  }

 private:
  Histogram& histogram_;
  std::chrono::steady_clock::time_point start_;
};

// Peak and current resident set size of this process, in bytes.
int64_t peakRssBytes();
int64_t currentRssBytes();

}  // namespace flatland::metrics
