// Place recognition by a bag of binary words, after DBoW2 (Galvez-Lopez and Tardos 2012) with a
// flat vocabulary: ORB descriptors are clustered into words by k-majority (k-means under the
// Hamming distance, the centre of a cluster its bitwise majority), each place becomes a tf-idf
// histogram of its words, and two places score 1 - |v_a - v_b|_1 / 2 (1: the same words, 0: none
// shared). The vocabulary is learnt from the places themselves as the map grows: rebuilt from a
// sample of all descriptors each time the number of places doubles, then every place is
// quantised again, so the cost stays linear in the number of places.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace flatland::odometry {

using OrbDescriptor = std::array<uint8_t, 32>;

class PlaceRecognizer {
 public:
  explicit PlaceRecognizer(int words);

  // Adds a place; returns its index (0, 1, ...).
  size_t add(std::vector<OrbDescriptor> descriptors);

  struct Match {
    size_t place;
    double score;  // in [0, 1]
  };
  // The places among [0, newest_allowed] most similar to `place`, best first (at most
  // `max_results`; none while there is no vocabulary yet).
  std::vector<Match> query(size_t place, size_t newest_allowed, size_t max_results) const;

  size_t size() const { return places_.size(); }
  size_t vocabularySize() const { return words_.size(); }

 private:
  void rebuildVocabulary();
  std::vector<std::pair<uint32_t, uint32_t>> quantise(const std::vector<OrbDescriptor>& d) const;

  struct Place {
    std::vector<OrbDescriptor> descriptors;
    std::vector<std::pair<uint32_t, uint32_t>> word_counts;  // (word, count), sorted by word
  };
  int wanted_words_;
  std::vector<OrbDescriptor> words_;
  std::vector<Place> places_;
  std::vector<uint32_t> places_with_word_;  // document frequency, for the idf
  size_t next_rebuild_ = 8;                 // places
};

}  // namespace flatland::odometry
