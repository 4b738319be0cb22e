// An index from 64-bit keys to 32-bit values with open addressing (linear probing, at most half
// full): the planners' searches look a key up for every move they try and RGBD-ICP one per
// voxel of a frame, where std::unordered_map's node per entry and pointer chase cost more than
// the rest of the work.
#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace flatland {

class FlatIndex {
 public:
  // The value stored under `key`, or `fallback`.
  int32_t find(uint64_t key, int32_t fallback = -1) const {
    if (slots_.empty()) return fallback;
    for (size_t slot = home(key);; slot = (slot + 1) & mask()) {
      if (slots_[slot].stored == 0) return fallback;
      if (slots_[slot].stored == key + 1) return slots_[slot].value;
    }
  }
  // Stores `value` under `key` unless the key is present; returns the value now stored and
  // whether it was inserted.
  std::pair<int32_t, bool> insert(uint64_t key, int32_t value) {
    if (2 * (size_ + 1) > slots_.size()) grow();
    for (size_t slot = home(key);; slot = (slot + 1) & mask()) {
      Slot& s = slots_[slot];
      if (s.stored == key + 1) return {s.value, false};
      if (s.stored == 0) {
        s = {key + 1, value};
        ++size_;
        return {value, true};
      }
    }
  }
  size_t size() const { return size_; }
  size_t memoryBytes() const { return slots_.capacity() * sizeof(Slot); }
  // Empties the index, keeping room for `capacity` keys without growing.
  void clear(size_t capacity = 0) {
    size_t slots = 1024;
    while (slots < 2 * capacity) slots *= 2;
    if (slots < slots_.size()) slots = slots_.size();
    slots_.assign(slots, Slot{});
    setShift();
    size_ = 0;
  }

 private:
  struct Slot {
    uint64_t stored = 0;  // key + 1; 0 is empty (the all-ones key is never used)
    int32_t value = 0;
  };
  size_t mask() const { return slots_.size() - 1; }
  size_t home(uint64_t key) const {  // Fibonacci hashing onto the table's bits
    return static_cast<size_t>((key * 0x9E3779B97F4A7C15ull) >> shift_);
  }
  void setShift() {
    shift_ = 64;
    for (size_t n = slots_.size(); n > 1; n >>= 1) --shift_;
  }
  void grow() {
    std::vector<Slot> old = std::move(slots_);
    slots_.assign(old.empty() ? 1024 : 2 * old.size(), Slot{});
    setShift();
    size_ = 0;
    for (const Slot& s : old)
      if (s.stored != 0) insert(s.stored - 1, s.value);
  }

  std::vector<Slot> slots_;
  int shift_ = 64;
  size_t size_ = 0;
};

}  // namespace flatland
