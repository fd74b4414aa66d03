// docs/cli.md is the command-line reference: every subcommand the `ocplab` binary has
// (as its `--help` lists them), every long option and every positional argument each
// one shows in its own `--help`, must be documented there, in the command's section
// ("## `ocplab <command>`").  A new option without documentation fails here.
#include <gtest/gtest.h>

#include "tests/support/cli_run.hpp"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace {

using ocplab::testing::CliRun;
using ocplab::testing::run_cli;

const std::string kReference = std::string(OCPLAB_TEST_SOURCE_DIR) + "/docs/cli.md";

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// CLI11's help: a section header ("Positionals:", "Options:", "Subcommands:") at column
/// 0, then one entry per line, its name in the first column after a two-space indent
/// (continuation lines of a long description are indented further).  Returns the first
/// word of every entry, per section.
std::map<std::string, std::vector<std::string>> help_sections(const std::string& help) {
  std::map<std::string, std::vector<std::string>> sections;
  std::string section;
  std::istringstream in(help);
  for (std::string line; std::getline(in, line);) {
    if (line.empty()) continue;
    if (line[0] != ' ') {
      section = line.back() == ':' ? line.substr(0, line.size() - 1) : std::string();
      continue;
    }
    if (section.empty() || line.size() < 3 || line.compare(0, 2, "  ") != 0 || line[2] == ' ') continue;
    std::istringstream words(line);
    std::string first;
    words >> first;
    sections[section].push_back(first);
  }
  return sections;
}

/// "-h,--help" -> {"--help"}; "--out" -> {"--out"}.
std::vector<std::string> long_names(const std::string& entry) {
  std::vector<std::string> names;
  std::stringstream ss(entry);
  for (std::string name; std::getline(ss, name, ',');) {
    if (name.rfind("--", 0) == 0 && name.size() > 2) names.push_back(name);
  }
  return names;
}

std::vector<std::string> subcommands() {
  const CliRun r = run_cli("--help");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  auto sections = help_sections(r.output);
  return sections["Subcommands"];
}

/// The text of "## `ocplab <command>`" up to the next "## " heading ("" if there is none).
std::string section_of(const std::string& doc, const std::string& command) {
  const std::string heading = "\n## `ocplab " + command + "`";
  std::size_t begin = doc.find(heading);
  // The heading must end there (`ocplab sweep` is not `ocplab sweep-merge`).
  while (begin != std::string::npos && doc.compare(begin + heading.size(), 1, "\n") != 0) {
    begin = doc.find(heading, begin + 1);
  }
  if (begin == std::string::npos) return "";
  const std::size_t end = doc.find("\n## ", begin + heading.size());
  return doc.substr(begin, end == std::string::npos ? std::string::npos : end - begin);
}

bool is_name_char(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_'; }

/// `token` occurs in `text` as a whole word written as code: "`--plan`" or "`--plan FILE`"
/// count for --plan, "`--plan-cache`" does not.
bool mentions_option(const std::string& text, const std::string& token) {
  const std::string needle = "`" + token;
  for (std::size_t at = text.find(needle); at != std::string::npos; at = text.find(needle, at + 1)) {
    const std::size_t after = at + needle.size();
    if (after >= text.size() || !is_name_char(text[after])) return true;
  }
  return false;
}

/// A positional is documented as <name> (in the synopsis or the argument list).
bool mentions_positional(const std::string& text, const std::string& name) {
  return text.find("<" + name + ">") != std::string::npos;
}

TEST(CliReference, HelpListsTheSubcommands) {
  const std::vector<std::string> commands = subcommands();
  ASSERT_FALSE(commands.empty()) << "no subcommand parsed from `ocplab --help`";
  for (const char* expected : {"run", "plan"}) {
    EXPECT_NE(std::find(commands.begin(), commands.end(), expected), commands.end())
        << expected << " missing from the subcommands parsed from `ocplab --help`";
  }
}

TEST(CliReference, EveryOptionAndArgumentOfEveryCommandIsInDocsCli) {
  const std::string doc = read_file(kReference);
  ASSERT_FALSE(doc.empty()) << "cannot read " << kReference;
  EXPECT_TRUE(mentions_option(doc, "--help")) << "docs/cli.md does not mention --help";
  const std::vector<std::string> commands = subcommands();
  ASSERT_FALSE(commands.empty());
  for (const std::string& command : commands) {
    const CliRun r = run_cli(command + " --help");
    ASSERT_EQ(r.exit_code, 0) << command << " --help:\n" << r.output;
    const std::string section = section_of(doc, command);
    ASSERT_FALSE(section.empty()) << "docs/cli.md has no section \"## `ocplab " << command << "`\"";
    auto sections = help_sections(r.output);
    int checked = 0;
    for (const std::string& entry : sections["Options"]) {
      for (const std::string& option : long_names(entry)) {
        if (option == "--help") continue;  // every command's, documented once at the top
        EXPECT_TRUE(mentions_option(section, option))
            << "docs/cli.md, section `ocplab " << command << "`, does not document " << option;
        ++checked;
      }
    }
    for (const std::string& positional : sections["Positionals"]) {
      EXPECT_TRUE(mentions_positional(section, positional))
          << "docs/cli.md, section `ocplab " << command << "`, does not document the argument <" << positional
          << ">";
      ++checked;
    }
    // Every command takes at least one option or argument: zero means the help was not parsed.
    EXPECT_GT(checked, 0) << "nothing parsed from `ocplab " << command << " --help`:\n" << r.output;
  }
}

TEST(CliReference, EveryCommandSectionIsARealCommand) {
  const std::string doc = read_file(kReference);
  ASSERT_FALSE(doc.empty()) << "cannot read " << kReference;
  const std::vector<std::string> commands = subcommands();
  const std::set<std::string> known(commands.begin(), commands.end());
  ASSERT_FALSE(known.empty());
  const std::string prefix = "## `ocplab ";
  std::istringstream in(doc);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(prefix, 0) != 0) continue;
    const std::size_t end = line.find('`', prefix.size());
    ASSERT_NE(end, std::string::npos) << line;
    const std::string command = line.substr(prefix.size(), end - prefix.size());
    EXPECT_TRUE(known.count(command)) << "docs/cli.md documents `ocplab " << command
                                      << "`, which `ocplab --help` does not list";
  }
}

}  // namespace
