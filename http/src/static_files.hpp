// Static files from one asset folder (internal to mvpd::http). The request path arrives
// percent-decoded exactly once (decode_path, in server.cpp); what is left must be
// a plain relative path whose canonical form stays inside the folder.
#pragma once

#include <string>

#include "mvpd/http/server.hpp"

namespace mvpd::http::detail {

// `root` must be canonical (realpath) without a trailing slash. `decoded_path` begins with '/'.
// Refused with 400: empty, "." or ".." segments, backslashes, '%' left after one decoding
// (double encoding), control characters. Refused with 404: a path that does not exist, whose
// canonical form (symlinks resolved) leaves `root`, or that is not a regular file. "/" serves
// index.html. Blocking: file I/O. Thread-safe.
Response serve_static_file(const std::string& root, const std::string& decoded_path,
                           std::size_t max_bytes);

}  // namespace mvpd::http::detail
