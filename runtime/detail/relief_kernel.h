#pragma once
// Which kernel marches the relief (runtime/relief.cpp): the AVX-512 one, 16 records side by side,
// where the CPU has AVX-512F (the default), or the scalar one. Both give the same sources bit for
// bit (tests/runtime/relief_test.cpp "ReliefKernel"); the switch exists for those tests and for
// runtime_bench's baseline. Not installed.

namespace machtex::detail {

enum class ReliefKernel {
  best,    // AVX-512 where the CPU has it, else scalar
  scalar,  // the scalar march alone
};
// Takes effect for the next march; not meant to change while one runs.
void set_relief_kernel(ReliefKernel kernel);
// "avx512" or "scalar": the kernel the next march runs.
const char* relief_kernel_name();

}  // namespace machtex::detail
