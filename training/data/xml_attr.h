// The one piece of XML reading the vehicle loaders share (TORCS car XML,
// torcs.h; Trigger Rally .vehicle files, trigger.h): the quoted value of an
// attribute inside one tag's text. Not a parser: no entities, no escapes.
#pragma once
#include <cctype>
#include <string>

namespace hbeo::data {

// The value of key="…" in `tag`, the key preceded by white space (a space,
// tab or line break: both formats put attributes on lines of their own).
inline bool xml_attr(const std::string& tag, const std::string& key, std::string* v) {
  const std::string k = key + "=\"";
  for (size_t p = tag.find(k); p != std::string::npos; p = tag.find(k, p + 1)) {
    if (p == 0 || !std::isspace(static_cast<unsigned char>(tag[p - 1]))) continue;
    const size_t s = p + k.size(), e = tag.find('"', s);
    if (e == std::string::npos) return false;
    *v = tag.substr(s, e - s);
    return true;
  }
  return false;
}

}  // namespace hbeo::data
