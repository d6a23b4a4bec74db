#pragma once
// The lines of a plain-text list as whitespace-separated fields: what every list reader of hdr3d
// (exposure lists, pose lists, data set file lists) starts from.

#include <sstream>
#include <string>
#include <vector>

namespace hdr3d {

struct FieldLine {
  int number = 0;  // 1-based line number in the text
  std::vector<std::string> fields;
};

// Every line that holds a field once '#' comments are cut, in order.
inline std::vector<FieldLine> SplitFieldLines(const std::string& text) {
  std::vector<FieldLine> out;
  std::istringstream in(text);
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream words(line);
    FieldLine f{n, {}};
    for (std::string w; words >> w;) f.fields.push_back(w);
    if (!f.fields.empty()) out.push_back(std::move(f));
  }
  return out;
}

}  // namespace hdr3d
