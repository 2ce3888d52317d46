#include "io/output.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>

#include "base/errors.hpp"

namespace silo::output {

namespace fs = std::filesystem;

namespace {

std::string reason(int err) { return std::strerror(err); }

const char* kind_of(mode_t m) {
  if (S_ISDIR(m)) return "a directory";
  if (S_ISCHR(m)) return "a character device";
  if (S_ISBLK(m)) return "a block device";
  if (S_ISFIFO(m)) return "a FIFO (named pipe)";
  if (S_ISSOCK(m)) return "a socket";
  return "not a regular file";
}

std::string folder_of(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  return parent.empty() ? std::string(".") : parent.string();
}

FaultHook fault_hook = nullptr;

std::string host_name() {
  char host[256] = {0};
  if (::gethostname(host, sizeof host - 1) != 0 || !*host) return "host";
  for (char* c = host; *c; ++c)
    if (*c == '/' || *c == '.') *c = '_';
  return host;
}

// The temporaries of `base` start so, then carry the writer's pid and host: ".f.h5.1234@node_1.".
std::string temporary_prefix(const std::string& base) { return "." + base + "."; }

// A unique file in `folder` named after `base` (hidden, ending in .tmp, with this process's pid and
// host: remove_stale_temporaries knows whose it is); returns its descriptor.
int make_unique(const std::string& folder, const std::string& base, std::string& name) {
  std::string pattern = folder + "/" + temporary_prefix(base) + std::to_string(::getpid()) + "@" + host_name() + ".XXXXXX.tmp";
  std::vector<char> buf(pattern.begin(), pattern.end());
  buf.push_back('\0');
  const int fd = mkstemps(buf.data(), 4);
  name.assign(buf.data());
  return fd;
}

// A writer killed (kill -9, a lost node) leaves its hidden temporary. The next writer of the same
// target removes those of this host whose process is gone; a live writer's (a concurrent one) stays.
void remove_stale_temporaries(const std::string& folder, const std::string& base) {
  const std::string prefix = temporary_prefix(base), host = "@" + host_name() + ".";
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(prefix, 0) != 0 || name.size() < 4 || name.compare(name.size() - 4, 4, ".tmp") != 0) continue;
    size_t at = prefix.size(), digits = 0;
    while (at + digits < name.size() && std::isdigit((unsigned char)name[at + digits])) ++digits;
    if (digits == 0 || name.compare(at + digits, host.size(), host) != 0) continue;
    const long pid = std::strtol(name.substr(at, digits).c_str(), nullptr, 10);
    if (pid > 0 && ::kill((pid_t)pid, 0) != 0 && errno == ESRCH) ::unlink(entry.path().c_str());
  }
}

}  // namespace

void set_fault_hook(FaultHook hook) { fault_hook = hook; }
void fault_point(const char* point) {
  if (fault_hook) fault_hook(point);
}

std::string check_target(const std::string& path) {
  if (path.empty()) throw InputError("an output path is empty");
  std::string target = path;
  struct stat st;
  if (lstat(path.c_str(), &st) == 0 && S_ISLNK(st.st_mode)) {
    std::error_code ec;
    const fs::path real = fs::canonical(path, ec);
    if (ec) throw InputError(path + ": a symbolic link whose target cannot be resolved (" + ec.message() + ")");
    target = real.string();
  }
  if (stat(target.c_str(), &st) == 0) {
    if (!S_ISREG(st.st_mode))
      throw InputError(path + ": is " + kind_of(st.st_mode) +
                       "; silo writes its outputs as regular files (by renaming a finished file onto the name) "
                       "and will not replace it");
  } else if (errno != ENOENT) {
    throw InputError(path + ": cannot inspect the output (" + reason(errno) + ")");
  }
  const std::string folder = folder_of(target);
  if (stat(folder.c_str(), &st) != 0) throw InputError(folder + ": the output folder of " + path + " does not exist");
  if (!S_ISDIR(st.st_mode)) throw InputError(folder + ": the output folder of " + path + " is not a directory");
  // The one reliable test of "can I create files here" (permissions, read-only file systems, root
  // squash): create one, then remove it. A full disk usually still allows an empty file: that is
  // found when the output is written, and reported then.
  std::string probe;
  const int fd = make_unique(folder, fs::path(target).filename().string(), probe);
  if (fd < 0)
    throw InputError(folder + ": cannot create files in the output folder of " + path + " (" + reason(errno) + ")");
  ::close(fd);
  ::unlink(probe.c_str());
  remove_stale_temporaries(folder, fs::path(target).filename().string());
  return target;
}

void check_distinct(const std::vector<std::pair<std::string, std::string>>& paths) {
  auto key = [](const std::string& p) {
    std::error_code ec;
    const fs::path abs = fs::absolute(p).lexically_normal();
    fs::path k = fs::weakly_canonical(abs, ec);
    return ec ? abs : k;
  };
  for (size_t i = 0; i < paths.size(); ++i)
    for (size_t j = i + 1; j < paths.size(); ++j) {
      const auto& [oa, a] = paths[i];
      const auto& [ob, b] = paths[j];
      std::error_code ec;
      const bool same = key(a) == key(b) || fs::equivalent(a, b, ec);
      if (same)
        throw InputError(oa + " and " + ob + " name the same file (" + a + (a == b ? "" : " = " + b) +
                         "): one would overwrite the other");
    }
}

StagedFile::StagedFile(std::string target, const void* data, size_t size) : target_(std::move(target)) {
  const int fd = make_unique(folder_of(target_), fs::path(target_).filename().string(), tmp_);
  if (fd < 0) throw RunError(target_ + ": cannot create a temporary file beside it (" + reason(errno) + ")");
  auto fail = [&](const char* what) {
    const int err = errno;
    ::close(fd);
    ::unlink(tmp_.c_str());
    tmp_.clear();
    throw RunError(target_ + ": " + what + " (" + reason(err) + "); nothing was written");
  };
  const mode_t mask = ::umask(0);  // mkstemp makes 0600; the output gets the usual 0666 & ~umask
  ::umask(mask);
  if (::fchmod(fd, 0666 & ~mask) != 0) fail("cannot set the permissions of the temporary file");
  const char* p = static_cast<const char*>(data);
  for (size_t done = 0; done < size;) {
    const size_t half = size / 2;
    const ssize_t n = ::write(fd, p + done, done < half ? half - done : size - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      if (n == 0) errno = EIO;
      fail("cannot write the output");
    }
    done += (size_t)n;
    if (done == half) fault_point("write");
  }
  if (::fsync(fd) != 0) fail("cannot flush the output to the disk");
  struct stat st;
  if (::fstat(fd, &st) != 0) fail("cannot inspect the temporary file");
  device_ = st.st_dev;
  inode_ = st.st_ino;
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp_.c_str());
    tmp_.clear();
    throw RunError(target_ + ": cannot close the output (" + reason(err) + "); nothing was written");
  }
  fault_point("staged");
}

StagedFile::~StagedFile() {
  if (!published_ && !tmp_.empty()) ::unlink(tmp_.c_str());
}

void StagedFile::publish() {
  if (::rename(tmp_.c_str(), target_.c_str()) != 0)
    throw RunError(target_ + ": cannot rename the finished file " + tmp_ + " into place (" + reason(errno) + ")");
  published_ = true;
  // The rename itself reaches the disk only with its folder.
  const int dir = ::open(folder_of(target_).c_str(), O_RDONLY | O_DIRECTORY);
  if (dir >= 0) {
    ::fsync(dir);
    ::close(dir);
  }
}

void StagedFile::withdraw() {
  // Only the file this writer put there: a concurrent writer's complete result is left alone.
  struct stat st;
  if (published_ && ::stat(target_.c_str(), &st) == 0 && st.st_dev == device_ && st.st_ino == inode_)
    ::unlink(target_.c_str());
  published_ = false;
  tmp_.clear();
}

}  // namespace silo::output
