#pragma once
// What the C++ tests read from a refused call: the message of its std::invalid_argument.
#include <stdexcept>
#include <string>

// The message of the std::invalid_argument that `f` throws ("" if it throws none).
template <class F>
std::string refusal(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

inline bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }
