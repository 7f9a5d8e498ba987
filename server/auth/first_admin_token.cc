#include "server/auth/first_admin_token.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "absl/strings/str_cat.h"
#include "base/status_macros.h"
#include "server/auth/token_secret.h"

namespace loopmap {

namespace {

absl::Status Errno(const std::string& what) {
  return absl::UnavailableError(absl::StrCat(what, ": ", std::strerror(errno)));
}

// Writes `text` to `path` through `path.tmp`, readable by the owner only.
absl::Status WritePrivateFile(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  ::unlink(tmp.c_str());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
  if (fd < 0) return Errno("cannot create " + tmp);
  // The umask can only take permissions away; fchmod makes sure of 0600.
  bool ok = ::fchmod(fd, 0600) == 0;
  size_t written = 0;
  while (ok && written < text.size()) {
    const ssize_t n = ::write(fd, text.data() + written, text.size() - written);
    if (n < 0 && errno == EINTR) continue;
    ok = n > 0;
    if (ok) written += static_cast<size_t>(n);
  }
  ok = ok && ::fsync(fd) == 0;
  const absl::Status failure = ok ? absl::OkStatus() : Errno("cannot write " + tmp);
  ::close(fd);
  if (!failure.ok()) {
    ::unlink(tmp.c_str());
    return failure;
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const absl::Status renamed = Errno("cannot rename " + tmp + " to " + path);
    ::unlink(tmp.c_str());
    return renamed;
  }
  return absl::OkStatus();
}

}  // namespace

std::string AdminTokenPath(const std::string& db_path) { return db_path + ".admin-token"; }

absl::StatusOr<bool> EnsureFirstAdminToken(TokenStore& tokens, const Clock& clock,
                                           const std::string& secret_path) {
  LM_ASSIGN_OR_RETURN(const int64_t count, tokens.CountTokens());
  if (count > 0) return false;
  LM_ASSIGN_OR_RETURN(const std::string secret, NewTokenSecret());
  LM_RETURN_IF_ERROR(WritePrivateFile(secret_path, secret + "\n"));
  TokenRecord admin;
  admin.name = "admin";
  admin.role = "admin";
  admin.created_micros = clock.NowMicros();
  LM_RETURN_IF_ERROR(tokens.AddToken(admin, Sha256Hex(secret)));
  return true;
}

}  // namespace loopmap
