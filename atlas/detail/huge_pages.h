#pragma once
// Large arrays written right after they are allocated, backed by transparent huge pages where the
// kernel grants them on request. Touching a fresh 4 KiB page costs about 11 us on the VMs this
// project runs on (docs/benchmarks.md), so the ~40 MB of texel samples of a 1024^2 atlas cost
// ~110 ms in page faults before a byte of them is computed; 2 MiB pages take 512 times fewer.
// Linux only (madvise(MADV_HUGEPAGE), honoured when /sys/kernel/mm/transparent_hugepage/enabled
// is `madvise` or `always`); elsewhere, and for memory malloc hands back already touched, this is
// a plain assign.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <new>
#include <type_traits>
#include <vector>

#ifdef __linux__
#include <sys/mman.h>
#endif

namespace machtex::detail {

// Below this a vector holds at most one whole huge page: not worth a system call.
constexpr size_t kHugePageMinBytes = size_t(4) << 20;

// Advises the whole 2 MiB-aligned blocks inside [data, data + bytes); a hint, so a refusal is
// ignored.
inline void advise_huge_pages(void* data, size_t bytes) {
#ifdef __linux__
  constexpr uintptr_t kHuge = uintptr_t(2) << 20;
  const uintptr_t begin = (reinterpret_cast<uintptr_t>(data) + kHuge - 1) & ~(kHuge - 1);
  const uintptr_t end = (reinterpret_cast<uintptr_t>(data) + bytes) & ~(kHuge - 1);
  if (end > begin) (void)madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#else
  (void)data;
  (void)bytes;
#endif
}

// v->assign(n, value), the storage advised for huge pages before it is first written when it is
// new and at least kHugePageMinBytes. malloc does not align it, so the partial 2 MiB blocks at
// either end (at most 4 MiB) still take 4 KiB pages; HugeArray has none.
template <class T>
void assign_on_huge_pages(std::vector<T>* v, size_t n, const T& value) {
  if (n > v->capacity() && n * sizeof(T) >= kHugePageMinBytes) {
    std::vector<T>().swap(*v);
    v->reserve(n);
    advise_huge_pages(v->data(), n * sizeof(T));
  }
  v->assign(n, value);
}

// A fixed-size array of a trivially copyable type; from kHugePageMinBytes on, its storage is
// whole 2 MiB blocks, aligned, advised for huge pages before it is first written.
template <class T>
class HugeArray {
  static_assert(std::is_trivially_copyable_v<T>, "HugeArray holds plain values");

 public:
  HugeArray() = default;
  HugeArray(size_t n, const T& value) : size_(n) {
    constexpr size_t kHuge = size_t(2) << 20;
    const size_t bytes = std::max<size_t>(1, n * sizeof(T));
    void* p = nullptr;
    if (bytes >= kHugePageMinBytes) {
      const size_t rounded = (bytes + kHuge - 1) / kHuge * kHuge;
      p = std::aligned_alloc(kHuge, rounded);
      if (p) advise_huge_pages(p, rounded);
    }
    if (!p) p = std::malloc(bytes);
    if (!p) throw std::bad_alloc();
    data_.reset(static_cast<T*>(p));
    std::uninitialized_fill_n(data_.get(), n, value);
  }
  T* data() { return data_.get(); }
  const T* data() const { return data_.get(); }
  size_t size() const { return size_; }
  T& operator[](size_t i) { return data_[i]; }
  const T& operator[](size_t i) const { return data_[i]; }

 private:
  struct Free {
    void operator()(T* p) const { std::free(p); }
  };
  std::unique_ptr<T[], Free> data_;
  size_t size_ = 0;
};

}  // namespace machtex::detail
