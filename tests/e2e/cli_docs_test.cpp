// docs/cli.md against the binary: for every subcommand, the options its headings list
// (`## vircam crop SCENE [--cameras ...] ...`, and `### vircam crop ...` for a second form) are
// exactly the long options its `--help` prints, so the page cannot drift from the command line.
#include <gtest/gtest.h>

#include <map>
#include <regex>
#include <set>
#include <sstream>

#include "tests/support/test_support.h"

namespace vircam {
namespace {

using testing::RunCommand;

// The first long name of each option line of a --help text ("  --scene,--mesh TEXT ..." gives
// --scene), without --help.
std::set<std::string> HelpOptions(const std::string& help) {
  std::set<std::string> names;
  const std::regex line(R"(^\s+(?:-[a-zA-Z],)?(--[a-z0-9][a-z0-9-]*))");
  std::stringstream in(help);
  for (std::string l; std::getline(in, l);) {
    std::smatch m;
    if (std::regex_search(l, m, line) && m[1] != "--help") names.insert(m[1]);
  }
  return names;
}

// The subcommands `vircam --help` lists.
std::vector<std::string> Subcommands() {
  const auto r = RunCommand(testing::VircamCommand("--help"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  std::vector<std::string> subs;
  std::stringstream in(r.out);
  bool in_list = false;
  for (std::string l; std::getline(in, l);) {
    if (l.rfind("Subcommands:", 0) == 0 || l.rfind("SUBCOMMANDS:", 0) == 0) {
      in_list = true;
      continue;
    }
    std::smatch m;
    if (in_list && std::regex_search(l, m, std::regex(R"(^\s+([a-z0-9][a-z0-9-]*)\s)"))) subs.push_back(m[1]);
  }
  return subs;
}

// docs/cli.md: the long options of every `## vircam SUB ...` / `### vircam SUB ...` heading, by SUB.
std::map<std::string, std::set<std::string>> DocumentedOptions() {
  const std::string doc = testing::ReadTextFile(testing::SourceDir() / "docs/cli.md");
  std::map<std::string, std::set<std::string>> out;
  std::stringstream in(doc);
  const std::regex heading(R"(^#{2,3} vircam ([a-z0-9][a-z0-9-]*)\b(.*)$)");
  const std::regex option(R"(--[a-z0-9][a-z0-9-]*)");
  for (std::string l; std::getline(in, l);) {
    std::smatch m;
    if (!std::regex_search(l, m, heading)) continue;
    std::set<std::string>& names = out[m[1]];
    const std::string rest = m[2];
    for (std::sregex_iterator it(rest.begin(), rest.end(), option), e; it != e; ++it) names.insert(it->str());
  }
  return out;
}

TEST(CliDocs, EveryHeadingListsExactlyTheOptionsOfItsHelp) {
  const auto documented = DocumentedOptions();
  const auto subs = Subcommands();
  ASSERT_GE(subs.size(), 10u);
  for (const std::string& sub : subs) {
    const auto r = RunCommand(testing::VircamCommand(sub + " --help"));
    ASSERT_EQ(r.exit_code, 0) << sub << ": " << r.err;
    const std::set<std::string> help = HelpOptions(r.out);
    auto it = documented.find(sub);
    ASSERT_NE(it, documented.end()) << "docs/cli.md has no '## vircam " << sub << "' heading";
    for (const std::string& o : help)
      EXPECT_TRUE(it->second.count(o)) << "vircam " << sub << " " << o << " is not in its docs/cli.md heading";
    for (const std::string& o : it->second)
      EXPECT_TRUE(help.count(o)) << "docs/cli.md lists " << o << " for vircam " << sub << ", which its --help does not have";
  }
  for (const auto& [sub, names] : documented)
    EXPECT_NE(std::find(subs.begin(), subs.end(), sub), subs.end()) << "docs/cli.md documents vircam " << sub
                                                                     << ", which the binary does not have";
}

}  // namespace
}  // namespace vircam
