// CHECK_INVARIANT: a fuzz target's invariant; when it fails it names the line
// and the condition on stderr, then aborts (the crash libFuzzer reports with
// the reproducer).
#ifndef LOOPMAP_TESTS_FUZZ_FUZZ_CHECK_H_
#define LOOPMAP_TESTS_FUZZ_FUZZ_CHECK_H_

#include <cstdio>
#include <cstdlib>

#define CHECK_INVARIANT(condition)                                                   \
  do {                                                                               \
    if (!(condition)) {                                                              \
      std::fprintf(stderr, "invariant failed, line %d: %s\n", __LINE__, #condition); \
      std::abort();                                                                  \
    }                                                                                \
  } while (false)

#endif  // LOOPMAP_TESTS_FUZZ_FUZZ_CHECK_H_
