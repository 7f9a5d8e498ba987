// The audit page (server/web/audit_page.html), embedded at build time.
#ifndef LOOPMAP_SERVER_WEB_EMBEDDED_PAGE_H_
#define LOOPMAP_SERVER_WEB_EMBEDDED_PAGE_H_

#include "absl/strings/string_view.h"

namespace loopmap {

extern const absl::string_view kAuditPage;

}  // namespace loopmap

#endif  // LOOPMAP_SERVER_WEB_EMBEDDED_PAGE_H_
