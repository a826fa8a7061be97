// Writing a command's output file whole, the same way in every tool: "-" means stdout; any other
// path is written atomically (base's write_file_atomically: a temporary beside it, fsync, rename),
// so a failed or killed run never leaves half a file behind.
//
// Thread context: the main thread (fails the subcommand through fail()). Blocking: file I/O.
#pragma once

#include <string>
#include <string_view>

namespace mvpd::cli {

// Writes `text` to `path` ("-": stdout). A failed write ends the subcommand with the status of
// its error (kIo: 1), the message prefixed with `flag` ("--json") when given.
void write_output(const std::string& path, std::string_view text, const std::string& flag = "");

}  // namespace mvpd::cli
