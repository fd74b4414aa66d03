#include "control/process_pool.hpp"

#include <poll.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <stdexcept>
#include <vector>

#include "core/interrupt.hpp"

namespace ocplab::control {
namespace {

void write_all(int fd, const std::string& text) {
  std::size_t off = 0;
  while (off < text.size()) {
    const ssize_t n = ::write(fd, text.data() + off, text.size() - off);
    if (n <= 0) ::_exit(3);
    off += static_cast<std::size_t>(n);
  }
}

}  // namespace

void run_forked(int count, int jobs, const std::function<std::string(int)>& work,
                const std::function<void(const ChildResult&)>& on_done) {
  if (jobs < 1) throw std::invalid_argument("run_forked: jobs must be >= 1");
  struct Child {
    pid_t pid;
    int fd;
    int index;
    std::string output;
  };
  std::vector<Child> children;
  // The parent unwinding (on_done threw, or core::Interrupted): no child outlives the call.
  struct Reaper {
    std::vector<Child>& children;
    ~Reaper() {
      for (const Child& c : children) {
        if (c.fd < 0) continue;
        ::kill(c.pid, SIGKILL);
        ::close(c.fd);
        int status = 0;
        while (::waitpid(c.pid, &status, 0) < 0 && errno == EINTR) {
        }
      }
    }
  } reaper{children};
  int next = 0;
  const auto launch = [&](int index) {
    int fds[2];
    if (::pipe(fds) != 0) throw std::runtime_error("pipe() failed");
    std::fflush(stdout);
    std::fflush(stderr);
    const pid_t pid = ::fork();
    if (pid < 0) throw std::runtime_error("fork() failed");
    if (pid == 0) {
      core::set_interrupt_check(nullptr);  // the parent's check is the parent's (the Python module's GIL)
      ::close(fds[0]);
      for (const Child& c : children) ::close(c.fd);  // the siblings' pipes are not ours
      int code = 0;
      try {
        write_all(fds[1], work(index));
      } catch (const std::exception& e) {
        write_all(fds[1], std::string("exception: ") + e.what());
        code = 4;
      }
      ::close(fds[1]);
      ::_exit(code);
    }
    ::close(fds[1]);
    children.push_back({pid, fds[0], index, {}});
  };
  while (next < count || !children.empty()) {
    while (next < count && static_cast<int>(children.size()) < jobs) launch(next++);
    // Read whatever the children send (a child blocks on a full pipe); a child whose
    // pipe reaches end-of-file has finished: reap it.
    std::vector<pollfd> fds;
    for (const Child& c : children) fds.push_back({c.fd, POLLIN, 0});
    if (::poll(fds.data(), fds.size(), -1) < 0) {
      if (errno != EINTR) throw std::runtime_error("poll() failed");
      core::interruption_point();  // a signal (Ctrl-C in the Python module) woke the wait
      continue;
    }
    for (std::size_t i = 0; i < fds.size(); ++i) {
      if (fds[i].revents == 0) continue;
      Child& c = *std::find_if(children.begin(), children.end(), [&](const Child& x) { return x.fd == fds[i].fd; });
      char buf[4096];
      const ssize_t n = ::read(c.fd, buf, sizeof buf);
      if (n > 0) {
        c.output.append(buf, static_cast<std::size_t>(n));
        continue;
      }
      ::close(c.fd);
      int status = 0;
      if (::waitpid(c.pid, &status, 0) < 0) throw std::runtime_error("waitpid() failed");
      ChildResult r;
      r.index = c.index;
      r.output = std::move(c.output);
      if (WIFSIGNALED(status)) {
        r.crashed = true;
        r.message = "killed by signal " + std::to_string(WTERMSIG(status));
      } else if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || r.output.empty()) {
        r.crashed = true;
        r.message = WIFEXITED(status) && WEXITSTATUS(status) == 4
                        ? r.output
                        : "exit code " + std::to_string(WEXITSTATUS(status)) + ", no result";
      }
      c.fd = -1;
      on_done(r);
      core::interruption_point();
    }
    children.erase(std::remove_if(children.begin(), children.end(), [](const Child& c) { return c.fd < 0; }),
                   children.end());
  }
}

}  // namespace ocplab::control
