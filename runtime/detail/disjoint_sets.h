#pragma once
// Union-find over 0..n-1 with path halving. The smaller root wins a union, so the roots (and
// every id derived from them in index order) do not depend on the order of the unions.

#include <cstddef>
#include <cstdint>
#include <numeric>
#include <vector>

namespace machtex::detail {

class DisjointSets {
 public:
  explicit DisjointSets(size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), 0u); }
  uint32_t find(uint32_t a) {
    while (parent_[a] != a) a = parent_[a] = parent_[parent_[a]];
    return a;
  }
  void unite(uint32_t a, uint32_t b) {
    a = find(a);
    b = find(b);
    if (a == b) return;
    if (a < b) std::swap(a, b);
    parent_[a] = b;
  }

 private:
  std::vector<uint32_t> parent_;
};

}  // namespace machtex::detail
