#include "results/provenance.hpp"

#include <unistd.h>

namespace vdvp::results {

const Provenance& provenance() {
  static const Provenance p = [] {
    Provenance q;
    q.vdvp_version = VDVP_VERSION;
    q.git_sha = VDVP_GIT_SHA;
    q.git_dirty = VDVP_GIT_DIRTY != 0;
    q.build_type = VDVP_BUILD_TYPE;
    char host[256] = {};
    if (gethostname(host, sizeof(host) - 1) == 0) q.host = host;
    if (q.host.empty()) q.host = "unknown";
    return q;
  }();
  return p;
}

}  // namespace vdvp::results
