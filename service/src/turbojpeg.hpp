// libturbojpeg for the daemon (camera previews, the frame link): the owned handle and its one
// error classifier. Internal to service/.
#pragma once

#include <turbojpeg.h>

#include <memory>
#include <string>

#include "mvpd/base/result.hpp"

namespace mvpd::service {

struct TjDeleter {
  void operator()(void* handle) const {
    if (handle) tjDestroy(handle);
  }
};
// A compressor or decompressor (tjInitCompress / tjInitDecompress); null when that failed.
using TjHandle = std::unique_ptr<void, TjDeleter>;

// What the failing call was given, which decides the code.
enum class TjData {
  kOwn,      // an image the daemon made, or none (initialisation, sizes): a failure is a bug or a
             // library limit, never the user's input: kInternal
  kForeign,  // bytes from outside the process (a frame off the network): kIo, one bad frame
             // that is counted while streaming goes on
};

// The library's last error for `handle` (null: the last initialisation's) as one sentence:
// "<what>: libturbojpeg: <its message>".
inline Error turbojpeg_error(tjhandle handle, TjData data, const std::string& what) {
  const char* why = tjGetErrorStr2(handle);
  return make_error(data == TjData::kForeign ? ErrorCode::kIo : ErrorCode::kInternal,
                    what + ": libturbojpeg: " + (why ? why : "unknown error"));
}

}  // namespace mvpd::service
