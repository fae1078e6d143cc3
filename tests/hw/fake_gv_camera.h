#pragma once
// Aravis's GigE Vision fake camera (arv-fake-gv-camera-0.8, Debian's aravis-tools) as a child
// process on the loopback interface, for the tests of the Aravis driver and of `loupe camera`.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>

extern char** environ;

namespace loupe::testing {

// arv-fake-gv-camera-0.8 on the loopback interface, killed at the end unless the test did.
class FakeGvCamera {
 public:
  static std::string find_binary() {
    const char* path = std::getenv("PATH");
    std::string dirs = path != nullptr ? path : "/usr/bin:/bin";
    size_t start = 0;
    while (start <= dirs.size()) {
      const size_t end = std::min(dirs.find(':', start), dirs.size());
      const std::filesystem::path candidate = std::filesystem::path(dirs.substr(start, end - start)) / kBinary;
      if (::access(candidate.c_str(), X_OK) == 0) return candidate.string();
      start = end + 1;
    }
    return {};
  }
  // serial: the device id is "Aravis-Fake-" + serial. One fake at a time can listen on
  // 127.0.0.1 (GVCP's port): tests in other processes that want one wait for it (a file lock,
  // held until this object goes), since ctest runs several test programs at once.
  explicit FakeGvCamera(const std::string& binary, const std::string& serial = "GV01") {
    lock_fd_ = ::open("/tmp/loupe-fake-gv-camera.lock", O_CREAT | O_RDWR | O_CLOEXEC, 0666);
    if (lock_fd_ >= 0) ::flock(lock_fd_, LOCK_EX);
    // posix_spawn, not fork: this process already runs Aravis's threads. The child's log goes to
    // /dev/null; it is not the test's output.
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
    posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
    std::string arg0 = binary, arg1 = "-i", arg2 = "127.0.0.1", arg3 = "-s", arg4 = serial;
    char* argv[] = {arg0.data(), arg1.data(), arg2.data(), arg3.data(), arg4.data(), nullptr};
    if (::posix_spawn(&pid_, binary.c_str(), &actions, nullptr, argv, environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&actions);
  }
  ~FakeGvCamera() {
    kill();
    if (lock_fd_ >= 0) ::close(lock_fd_);  // releases the lock
  }
  void kill() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
    pid_ = -1;
  }
  bool started() const { return pid_ > 0; }

  static constexpr const char* kBinary = "arv-fake-gv-camera-0.8";

 private:
  pid_t pid_ = -1;
  int lock_fd_ = -1;
};

}  // namespace loupe::testing
