#include "odometry/place_recognition.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>

namespace flatland::odometry {
namespace {

constexpr int kClusteringIterations = 8;
constexpr size_t kSamplesPerWord = 50;

int hamming(const OrbDescriptor& a, const OrbDescriptor& b) {
  int distance = 0;
  for (size_t i = 0; i < a.size(); i += 8) {
    uint64_t x, y;
    std::memcpy(&x, a.data() + i, 8);
    std::memcpy(&y, b.data() + i, 8);
    distance += std::popcount(x ^ y);
  }
  return distance;
}

// Quantising a keyframe compares each of its descriptors with every word. Debian builds for
// x86-64 without the popcnt instruction, where std::popcount is a library call: a clone with
// popcnt, picked at load time on CPUs that have it, does this 4.6 times faster. Not under
// ThreadSanitizer: the clone's resolver runs before its runtime is up and crashes the program.
#if defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define FLATLAND_THREAD_SANITIZER 1
#endif
#endif
#if defined(__x86_64__) && !defined(__SANITIZE_THREAD__) && !defined(FLATLAND_THREAD_SANITIZER)
__attribute__((target_clones("popcnt", "default")))
#endif
size_t
nearest(const std::vector<OrbDescriptor>& words, const OrbDescriptor& d) {
  size_t best = 0;
  int best_distance = std::numeric_limits<int>::max();
  for (size_t w = 0; w < words.size(); ++w) {
    if (const int h = hamming(words[w], d); h < best_distance) best = w, best_distance = h;
  }
  return best;
}

}  // namespace

PlaceRecognizer::PlaceRecognizer(int words) : wanted_words_(words) {}

size_t PlaceRecognizer::add(std::vector<OrbDescriptor> descriptors) {
  places_.push_back({std::move(descriptors), {}});
  if (places_.size() >= next_rebuild_) {
    rebuildVocabulary();
    next_rebuild_ *= 2;
  } else if (!words_.empty()) {
    Place& place = places_.back();
    place.word_counts = quantise(place.descriptors);
    for (const auto& [word, count] : place.word_counts) ++places_with_word_[word];
  }
  return places_.size() - 1;
}

std::vector<std::pair<uint32_t, uint32_t>> PlaceRecognizer::quantise(
    const std::vector<OrbDescriptor>& descriptors) const {
  std::vector<uint32_t> words;
  words.reserve(descriptors.size());
  for (const auto& d : descriptors) words.push_back(static_cast<uint32_t>(nearest(words_, d)));
  std::sort(words.begin(), words.end());
  std::vector<std::pair<uint32_t, uint32_t>> counts;
  for (uint32_t w : words) {
    if (!counts.empty() && counts.back().first == w) {
      ++counts.back().second;
    } else {
      counts.emplace_back(w, 1);
    }
  }
  return counts;
}

void PlaceRecognizer::rebuildVocabulary() {
  size_t total = 0;
  for (const Place& p : places_) total += p.descriptors.size();
  const size_t wanted_samples = kSamplesPerWord * static_cast<size_t>(wanted_words_);
  const size_t stride = std::max<size_t>(1, total / wanted_samples);
  std::vector<OrbDescriptor> samples;
  size_t i = 0;
  for (const Place& p : places_) {
    for (const auto& d : p.descriptors) {
      if (i++ % stride == 0) samples.push_back(d);
    }
  }
  if (samples.empty()) return;
  // Centres start at evenly spaced samples (they come in place order, so spread over places).
  const size_t k = std::min(samples.size(), static_cast<size_t>(wanted_words_));
  std::vector<OrbDescriptor> centres;
  for (size_t c = 0; c < k; ++c) centres.push_back(samples[c * samples.size() / k]);
  std::vector<size_t> assignment(samples.size());
  for (int iteration = 0; iteration < kClusteringIterations; ++iteration) {
    for (size_t s = 0; s < samples.size(); ++s) assignment[s] = nearest(centres, samples[s]);
    // Each centre becomes the bitwise majority of its members; an empty cluster keeps its centre.
    std::vector<std::array<uint32_t, 256>> ones(k);
    std::vector<uint32_t> members(k, 0);
    for (auto& o : ones) o.fill(0);
    for (size_t s = 0; s < samples.size(); ++s) {
      const size_t c = assignment[s];
      ++members[c];
      for (int bit = 0; bit < 256; ++bit) ones[c][bit] += (samples[s][bit / 8] >> (bit % 8)) & 1;
    }
    for (size_t c = 0; c < k; ++c) {
      if (members[c] == 0) continue;
      OrbDescriptor centre{};
      for (int bit = 0; bit < 256; ++bit) {
        if (2 * ones[c][bit] > members[c]) centre[bit / 8] |= static_cast<uint8_t>(1 << (bit % 8));
      }
      centres[c] = centre;
    }
  }
  words_ = std::move(centres);
  places_with_word_.assign(words_.size(), 0);
  for (Place& p : places_) {
    p.word_counts = quantise(p.descriptors);
    for (const auto& [word, count] : p.word_counts) ++places_with_word_[word];
  }
}

std::vector<PlaceRecognizer::Match> PlaceRecognizer::query(size_t place, size_t newest_allowed,
                                                           size_t max_results) const {
  std::vector<Match> matches;
  if (words_.empty() || place >= places_.size()) return matches;
  const double n = static_cast<double>(places_.size());
  // The L1-normalised tf-idf histogram of a place, sparse and sorted by word.
  auto histogram = [&](const Place& p) {
    std::vector<std::pair<uint32_t, double>> h;
    double sum = 0;
    for (const auto& [word, count] : p.word_counts) {
      const double weight = count * std::log(n / std::max<uint32_t>(1, places_with_word_[word]));
      if (weight > 0) h.emplace_back(word, weight), sum += weight;
    }
    for (auto& entry : h) entry.second /= sum;
    return h;
  };
  const auto q = histogram(places_[place]);
  if (q.empty()) return matches;
  for (size_t other = 0; other <= std::min(newest_allowed, places_.size() - 1); ++other) {
    if (other == place) continue;
    const auto h = histogram(places_[other]);
    // 1 - |q - h|_1 / 2 = sum over shared words of min(q_w, h_w), both normalised.
    double score = 0;
    for (size_t a = 0, b = 0; a < q.size() && b < h.size();) {
      if (q[a].first < h[b].first) {
        ++a;
      } else if (h[b].first < q[a].first) {
        ++b;
      } else {
        score += std::min(q[a].second, h[b].second);
        ++a, ++b;
      }
    }
    matches.push_back({other, score});
  }
  std::sort(matches.begin(), matches.end(),
            [](const Match& a, const Match& b) { return a.score > b.score; });
  if (matches.size() > max_results) matches.resize(max_results);
  return matches;
}

}  // namespace flatland::odometry
