#pragma once
// Invariant checks: a broken invariant inside the code prints the values and aborts. These are
// for programming errors only; bad input gets a Status (status.h).

#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>

namespace machtex::detail {
[[noreturn]] inline void check_failed(const char* file, int line, const std::string& what) {
  std::fprintf(stderr, "%s:%d: MACHTEX_CHECK failed: %s\n", file, line, what.c_str());
  std::fflush(stderr);
  std::abort();
}
template <class A, class B>
std::string check_operands(const char* expr, const A& a, const B& b) {
  std::ostringstream os;
  os << expr << " (" << a << " vs " << b << ")";
  return os.str();
}
}  // namespace machtex::detail

#define MACHTEX_CHECK(cond) \
  do { if (!(cond)) ::machtex::detail::check_failed(__FILE__, __LINE__, #cond); } while (0)

#define MACHTEX_CHECK_OP(a, op, b)                                                          \
  do {                                                                                      \
    if (!((a)op(b)))                                                                        \
      ::machtex::detail::check_failed(                                                      \
          __FILE__, __LINE__, ::machtex::detail::check_operands(#a " " #op " " #b, (a), (b))); \
  } while (0)

#define MACHTEX_CHECK_EQ(a, b) MACHTEX_CHECK_OP(a, ==, b)
#define MACHTEX_CHECK_NE(a, b) MACHTEX_CHECK_OP(a, !=, b)
#define MACHTEX_CHECK_LT(a, b) MACHTEX_CHECK_OP(a, <, b)
#define MACHTEX_CHECK_LE(a, b) MACHTEX_CHECK_OP(a, <=, b)
#define MACHTEX_CHECK_GT(a, b) MACHTEX_CHECK_OP(a, >, b)
#define MACHTEX_CHECK_GE(a, b) MACHTEX_CHECK_OP(a, >=, b)
