// One flag vocabulary (docs/tools.md, "One vocabulary"): every tool's --help is walked and
// checked against the table of shared flags there, the renamed options still work (with a
// warning), and each tool's own section of docs/tools.md documents only flags the tool has.

#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "test_util.h"

namespace hdr3d {
namespace {

namespace fs = std::filesystem;

// One option as --help prints it: its kind of value (TEXT, INT, FLOAT; "" for a flag) and its
// description.
struct HelpOption {
  std::string value;
  std::string text;
  int long_names = 1;
};
using Help = std::map<std::string, HelpOption>;  // by long name, "--out"

std::string Trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t");
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(" \t") - a + 1);
}

// CLI11's layout: "  NAMES [TYPE[:CHECK][=DEFAULT] [...]] [REQUIRED]   DESCRIPTION", the
// description on the next line when the left column is too wide.
Help ParseHelp(const std::string& help) {
  Help out;
  std::istringstream in(help);
  std::string line, current;
  while (std::getline(in, line)) {
    const std::string t = Trim(line);
    if (t.empty()) continue;
    if (line.rfind("  -", 0) == 0) {
      const size_t gap = t.find("  ");
      const std::string left = t.substr(0, gap);
      const std::string desc = gap == std::string::npos ? "" : Trim(t.substr(gap));
      std::istringstream words(left);
      std::string names, type;
      words >> names >> type;
      std::string name;
      int long_names = 0;
      std::stringstream parts(names);
      for (std::string n; std::getline(parts, n, ',');) {
        if (n.rfind("--", 0) == 0) name = n, ++long_names;
      }
      if (name.empty()) continue;
      type = type.substr(0, type.find_first_of(":= "));
      if (type == "REQUIRED") type.clear();
      out[name] = {type, desc, long_names};
      current = name;
    } else if (!current.empty() && line.rfind("    ", 0) == 0) {
      out[current].text += " " + t;
    } else {
      current.clear();
    }
  }
  return out;
}

std::vector<std::string> Tools() {
  std::vector<std::string> tools;
  for (const auto& e : fs::directory_iterator(HDR3D_TOOLS_DIR)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("hdr3d-", 0) == 0 && e.is_regular_file() && e.path().extension().empty()) {
      tools.push_back(name);
    }
  }
  std::sort(tools.begin(), tools.end());
  return tools;
}

std::map<std::string, Help> AllHelp(const test::ScratchDir& dir) {
  std::map<std::string, Help> all;
  for (const std::string& tool : Tools()) {
    const test::ToolResult r = test::RunTool(dir, tool + " --help");
    EXPECT_EQ(r.exit_code, 0) << tool;
    all[tool] = ParseHelp(r.out);
    EXPECT_GE(all[tool].size(), 6u) << tool << ": could not read its --help:\n" << r.out;
  }
  return all;
}

std::vector<std::string> Cells(const std::string& row) {
  std::vector<std::string> cells;
  std::stringstream s(row);
  std::string cell;
  std::getline(s, cell, '|');  // before the first bar
  while (std::getline(s, cell, '|')) cells.push_back(Trim(cell));
  if (!cells.empty() && cells.back().empty()) cells.pop_back();
  return cells;
}

// The rows of the markdown tables between `heading` and the next heading (of its level or above
// with `subsections`).
std::vector<std::vector<std::string>> TableRows(const std::string& doc, const std::string& heading,
                                                bool subsections = false) {
  std::vector<std::vector<std::string>> rows;
  const size_t at = doc.find("\n" + heading + "\n");
  if (at == std::string::npos) return rows;
  const std::string level = heading.substr(0, heading.find(' ') + 1);
  std::istringstream in(doc.substr(at + heading.size() + 2));
  std::string line;
  bool header = true;
  while (std::getline(in, line)) {
    if (line.rfind("#", 0) == 0 && (!subsections || line.find(' ') <= level.size() - 1)) break;
    if (line.rfind("|", 0) != 0) {
      header = true;
      continue;
    }
    if (header) {  // the header row, then |---|
      if (line.find("---") != std::string::npos) header = false;
      continue;
    }
    rows.push_back(Cells(line));
  }
  return rows;
}

// "`-h, --help`" -> "--help"; "`--camera FILE.yaml`" -> "--camera".
std::string LongName(const std::string& cell) {
  static const std::regex re("--[a-z0-9-]+");
  std::smatch m;
  return std::regex_search(cell, m, re) ? m.str() : "";
}

const std::string kDoc = std::string(HDR3D_SOURCE_DIR) + "/docs/tools.md";

struct Row {
  std::string value, unit;
  std::set<std::string> tools;
};

std::map<std::string, Row> SharedFlagTable(const std::vector<std::string>& tools) {
  std::map<std::string, Row> table;
  for (const auto& cells :
       TableRows(test::ReadText(kDoc), "## One vocabulary: the flags several tools share")) {
    EXPECT_EQ(cells.size(), 5u) << cells[0];
    if (cells.size() != 5) continue;
    Row row;
    row.value = cells[1] == "—" ? "" : cells[1];
    row.unit = cells[2] == "—" ? "" : cells[2];
    if (cells[4] == "every tool") {
      row.tools.insert(tools.begin(), tools.end());
    } else {
      std::stringstream s(cells[4]);
      for (std::string t; std::getline(s, t, ',');) row.tools.insert("hdr3d-" + Trim(t));
    }
    const std::string name = LongName(cells[0]);
    EXPECT_EQ(table.count(name), 0u) << name << " has two rows";
    table[name] = row;
  }
  return table;
}

std::string Join(const std::set<std::string>& s) {
  std::string out;
  for (const std::string& x : s) out += (out.empty() ? "" : ", ") + x;
  return out;
}

TEST(Vocabulary, EverySharedFlagHasOneMeaningOneValueAndOneUnit) {
  test::ScratchDir dir;
  const std::vector<std::string> tools = Tools();
  ASSERT_GE(tools.size(), 16u);
  const std::map<std::string, Help> help = AllHelp(dir);
  const std::map<std::string, Row> table = SharedFlagTable(tools);
  ASSERT_GE(table.size(), 30u) << "the table in " << kDoc << " was not found or is short";

  std::map<std::string, std::set<std::string>> users;  // flag -> the tools that have it
  for (const auto& [tool, options] : help) {
    for (const auto& [name, option] : options) {
      users[name].insert(tool);
      EXPECT_EQ(option.long_names, 1) << tool << " " << name << ": one option, one name";
    }
  }
  for (const auto& [name, who] : users) {
    if (who.size() < 2) continue;
    const auto row = table.find(name);
    if (row == table.end()) {
      ADD_FAILURE() << name << " is shared by " << Join(who) << " but has no row in " << kDoc;
      continue;
    }
    EXPECT_EQ(Join(row->second.tools), Join(who)) << name << ": the tools in the table";
    for (const std::string& tool : who) {
      const HelpOption& o = help.at(tool).at(name);
      EXPECT_EQ(o.value, row->second.value) << tool << " " << name << ": kind of value";
      // The unit: in the help text of every tool that has the flag.
      if (!row->second.unit.empty()) {
        const std::string& unit = row->second.unit;  // "metres" -> "metre"
        const std::string word = unit.substr(unit.rfind(' ') + 1);
        const std::string stem = word.substr(0, word.size() - 1);
        EXPECT_NE(o.text.find(stem), std::string::npos)
            << tool << " " << name << ": its help does not name the unit (" << row->second.unit
            << "): " << o.text;
      }
    }
  }
  for (const auto& [name, row] : table) {
    EXPECT_GE(users[name].size(), 2u) << name << ": a row for a flag fewer than two tools have";
  }
  // A unit in a name is the same unit everywhere, shared or not.
  const std::map<std::string, std::string> suffixes = {
      {"-m", "metres"},  {"-rad", "radians"}, {"-px", "pixels"},   {"-ms", "milliseconds"},
      {"-s", "seconds"}, {"-deg", "degrees"}, {"-mb", "megabytes"}};
  for (const auto& [name, row] : table) {
    for (const auto& [suffix, unit] : suffixes) {
      if (name.size() > suffix.size() &&
          name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0) {
        EXPECT_EQ(row.unit, unit) << name;
      }
    }
  }
}

// The renamed options: hidden from --help, still read (with a one-line warning), and the new
// name is there.
TEST(Vocabulary, RenamedOptionsStillWorkWithAWarningAndAreHidden) {
  test::ScratchDir dir;
  const std::map<std::string, Help> help = AllHelp(dir);
  const auto rows = TableRows(test::ReadText(kDoc), "### Renamed options");
  ASSERT_GE(rows.size(), 7u);
  // The rest of a command line that parses, and then fails on a missing input (so that the
  // run ends once the warning is printed).
  const std::string missing = dir / "missing";
  const std::map<std::string, std::string> rest = {
      {"hdr3d-render",
       "--cloud " + missing + ".ply --rig " + missing + ".yaml --png " + dir / "o.png"},
      {"hdr3d-merge-image", "--response " + missing + ".yaml -o " + dir / "o.exr"},
      {"hdr3d-merge-cloud", missing + "1.ply " + missing + "2.ply -o " + dir / "o.ply"},
      {"hdr3d-synth", "--rig " + missing + ".yaml --scene " + missing + "s.yaml -o " + dir / "o"}};
  int option_renames = 0;
  for (const auto& cells : rows) {
    ASSERT_EQ(cells.size(), 4u);
    const std::string tool = cells[0];
    const std::string old_name = LongName(cells[1]), new_name = LongName(cells[2]);
    ASSERT_TRUE(help.count(tool)) << tool;
    EXPECT_TRUE(help.at(tool).count(new_name)) << tool << " has no " << new_name;
    if (old_name == new_name) continue;  // a value that changed meaning (tested by the tool)
    ++option_renames;
    if (help.at(tool).count(old_name)) {
      // An old name that is a new option of the tool (hdr3d-render --camera): only its value's
      // old meaning is kept, which the next case tests.
      continue;
    }
    ASSERT_TRUE(rest.count(tool)) << tool;
    std::string value = old_name == "--frames" ? missing + ".yaml" : "x.exr";
    if (old_name == "--from-camera") value = "kinect0";
    if (old_name == "--sample-spacing-rad") value = "0.002";
    if (old_name == "--refine-icp") value = "";
    const test::ToolResult r =
        test::RunTool(dir, tool + " " + old_name + " " + value + " " + rest.at(tool));
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find("warning: " + old_name + " is now " + new_name), std::string::npos)
        << tool << " " << old_name << ":\n"
        << r.err;
    EXPECT_EQ(r.err.find("usage error"), std::string::npos) << r.err;
    EXPECT_EQ(test::Lines(r.err), 2) << r.err;  // the warning and the missing input
  }
  EXPECT_GE(option_renames, 6);
  // render --camera with a virtual camera YAML (the old meaning) is read as --view.
  test::WriteText(dir / "view.yaml", "%YAML:1.0\n---\nformat: hdr3d-virtual-camera\nversion: 1\n");
  const test::ToolResult r =
      test::RunTool(dir, "hdr3d-render --cloud " + missing + ".ply --camera " + dir / "view.yaml" +
                             " --png " + dir / "o.png");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--camera FILE is now --view FILE"), std::string::npos) << r.err;
  // American spellings of "colour" options and choices are read silently.
  const test::ToolResult c =
      test::RunTool(dir, "hdr3d-render --cloud " + missing + ".ply --rig " + missing +
                             ".yaml --camera k " + "--sensor color --png " + dir / "o.png");
  EXPECT_EQ(c.exit_code, 2);
  EXPECT_EQ(c.err.find("usage error"), std::string::npos) << c.err;
  EXPECT_EQ(c.err.find("warning"), std::string::npos) << c.err;
  const test::ToolResult m = test::RunTool(
      dir, "hdr3d-comparagram " + missing + "1.png " + missing + "2.png --mask-color 0,0,255");
  EXPECT_EQ(m.exit_code, 2);
  EXPECT_EQ(m.err.find("usage error"), std::string::npos) << m.err;
  EXPECT_NE(m.err.find("missing1.png"), std::string::npos) << m.err;
}

// Each tool's section of docs/tools.md documents only flags the tool has (old names only in the
// table of renamed options), so the docs cannot keep a flag that was renamed or removed.
TEST(Vocabulary, EachToolsDocsNameOnlyItsFlags) {
  test::ScratchDir dir;
  const std::map<std::string, Help> help = AllHelp(dir);
  const std::string doc = test::ReadText(kDoc);
  int checked = 0;
  for (const auto& [tool, options] : help) {
    const auto rows = TableRows(doc, "## " + tool, true);
    for (const auto& cells : rows) {
      if (cells.empty() || cells[0].rfind("`-", 0) != 0) continue;
      const std::string name = LongName(cells[0]);
      if (name.empty()) continue;
      ++checked;
      EXPECT_TRUE(options.count(name)) << kDoc << ", section " << tool << ": documents " << name
                                       << ", which " << tool << " --help does not list";
    }
  }
  EXPECT_GT(checked, 100);
}

}  // namespace
}  // namespace hdr3d
