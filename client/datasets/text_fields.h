// Field parsing shared by the dataset readers (CARMEN, KITTI): errors that
// name the file and 1-based line, and finite numbers that name their field.
#ifndef LOOPMAP_CLIENT_DATASETS_TEXT_FIELDS_H_
#define LOOPMAP_CLIENT_DATASETS_TEXT_FIELDS_H_

#include <cstdint>
#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace loopmap::datasets_internal {

// "name:line", the prefix of every reader error.
std::string Where(const std::string& name, int64_t line);

// `token` as a finite double; INVALID_ARGUMENT "name:line: field 'token' is
// not a finite number" otherwise.
absl::StatusOr<double> Number(absl::string_view token, const std::string& name, int64_t line,
                              absl::string_view field);

}  // namespace loopmap::datasets_internal

#endif  // LOOPMAP_CLIENT_DATASETS_TEXT_FIELDS_H_
