// Status propagation macros. abseil 20220623 (Debian 12) has no public
// RETURN_IF_ERROR / ASSIGN_OR_RETURN, so loopmap carries its own two.
#ifndef LOOPMAP_BASE_STATUS_MACROS_H_
#define LOOPMAP_BASE_STATUS_MACROS_H_

#include <utility>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

#define LM_STATUS_CONCAT_INNER_(a, b) a##b
#define LM_STATUS_CONCAT_(a, b) LM_STATUS_CONCAT_INNER_(a, b)

// Returns from the enclosing function if `expr` (a Status) is not OK.
#define LM_RETURN_IF_ERROR(expr)                  \
  do {                                            \
    ::absl::Status lm_status_ = (expr);           \
    if (!lm_status_.ok()) return lm_status_;      \
  } while (false)

// `LM_ASSIGN_OR_RETURN(auto x, Foo());` binds the value of a StatusOr or returns
// its error from the enclosing function.
#define LM_ASSIGN_OR_RETURN(lhs, expr) \
  LM_ASSIGN_OR_RETURN_IMPL_(LM_STATUS_CONCAT_(lm_statusor_, __LINE__), lhs, expr)

#define LM_ASSIGN_OR_RETURN_IMPL_(statusor, lhs, expr) \
  auto statusor = (expr);                              \
  if (!statusor.ok()) return std::move(statusor).status(); \
  lhs = std::move(statusor).value()

#endif  // LOOPMAP_BASE_STATUS_MACROS_H_
