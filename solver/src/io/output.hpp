// Writing an output file so that nothing is lost and nothing corrupt looks finished
// (docs/reliability.md, "How an output is written"): the target is checked before any work, the
// complete bytes go to a unique temporary file beside it, are flushed to the disk, and only then
// renamed onto the target. Every failure names the path and the system's reason.
#pragma once

#include <sys/types.h>

#include <cstddef>
#include <string>
#include <utility>
#include <vector>

namespace silo::output {

// Checks that `path` can be written, before the run: an absent or regular file (a symbolic link is
// resolved to the file it names) in an existing folder where files can be created. Refuses
// directories, devices, FIFOs and sockets. Returns the path to write (the link's target for a link).
// Throws InputError naming the path and the reason.
std::string check_target(const std::string& path);

// Test-only (docs/reliability.md, "Faults injected on purpose"): called at the named points of a write,
// "write" (the temporary half written), "staged" (complete, not yet renamed) and "between-renames" (a
// command's first output renamed into place, the next not yet). No hook is set in `silo`; the tests'
// build of the command line (silo_fault_injection) stops itself there.
using FaultHook = void (*)(const char* point);
void set_fault_hook(FaultHook hook);
void fault_point(const char* point);

// Refuses (InputError) two of the named paths that are the same file: an output that would overwrite
// an input, or two outputs of one command that would overwrite each other. Pairs are (option, path).
void check_distinct(const std::vector<std::pair<std::string, std::string>>& named_paths);

// Complete bytes in a unique temporary file in the target's folder (mkstemp: concurrent writers never
// share it), written, fsync'ed and closed. publish() renames it onto the target; the destructor removes
// it if publish() was not reached. Throws RunError with the target, the temporary and strerror.
class StagedFile {
 public:
  StagedFile(std::string target, const void* data, size_t size);
  StagedFile(const StagedFile&) = delete;
  StagedFile& operator=(const StagedFile&) = delete;
  ~StagedFile();
  void publish();
  // Undo a publish (the outputs of one command land together): removes the target if it is still
  // the file this writer published.
  void withdraw();
  const std::string& target() const { return target_; }

 private:
  std::string target_, tmp_;
  bool published_ = false;
  dev_t device_ = 0;  // the temporary's identity, to withdraw only our own file
  ino_t inode_ = 0;
};

}  // namespace silo::output
