// `ocplab report DIR`: figures and index.html for a run, plan, sweep or compare directory, drawn by
// reports/ocplab_report.py with a Python 3 that has matplotlib and numpy.
#include <cstdio>
#include <cstdlib>
#include <string>
#include <sys/wait.h>
#include <vector>

#include "apps/command_support.hpp"
#include "apps/commands.hpp"
#include "problems/data_directory.hpp"

namespace ocplab::apps {
namespace {

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

int exit_status(int raw) { return raw == -1 ? -1 : (WIFEXITED(raw) ? WEXITSTATUS(raw) : -1); }

}  // namespace

std::string find_report_python(std::vector<std::string>* tried) {
  std::vector<std::string> candidates;
  if (const char* env = std::getenv("OCPLAB_PYTHON"); env && *env) {
    candidates.emplace_back(env);  // an explicit choice is the only one tried
  } else {
    candidates.emplace_back("/usr/bin/python3");  // Debian's, where python3-matplotlib installs
    candidates.emplace_back("python3");
  }
  for (const std::string& py : candidates) {
    if (tried) tried->push_back(py);
    const std::string probe = shell_quote(py) + " -c 'import matplotlib, numpy' >/dev/null 2>&1";
    if (exit_status(std::system(probe.c_str())) == 0) return py;
  }
  return "";
}

int run_report(const ReportArgs& args) {
  return run_guarded([&] {
    std::vector<std::string> tried;
    const std::string py = find_report_python(&tried);
    if (py.empty()) {
      std::string list;
      for (const std::string& t : tried) list += (list.empty() ? "" : ", ") + t;
      std::fprintf(stderr,
                   "ocplab: error: report needs Python 3 with matplotlib and numpy (Debian: apt-get install "
                   "python3-matplotlib python3-numpy; or set OCPLAB_PYTHON); tried: %s\n",
                   list.c_str());
      return 1;
    }
    const std::string script = problems::data_directory() + "/reports/ocplab_report.py";
    std::fflush(stdout);
    const int code =
        exit_status(std::system((shell_quote(py) + " " + shell_quote(script) + " " + shell_quote(args.dir)).c_str()));
    return code == 0 ? 0 : (code == 2 ? 2 : 1);
  });
}

void register_report_command(CLI::App& app) {
  add_command(app, "report", "Figures (PNG, PDF) and DIR/report/index.html for a run, plan, sweep or compare directory", run_report,
              [](CLI::App& cmd, ReportArgs& args) {
                cmd.add_option("dir", args.dir,
                               "A directory written by `ocplab run` (steps.csv), `plan` (plan.csv), `sweep` (sweep.csv) or `compare` "
                               "(compare.json)")
                    ->required();
              });
}

}  // namespace ocplab::apps
