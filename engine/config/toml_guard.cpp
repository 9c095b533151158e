#include "toml_guard.hpp"

#include <algorithm>
#include <vector>

namespace taxidyn::config {

namespace {

// The code point of the valid UTF-8 sequence at s[i] and its length; 0 if invalid.
std::size_t decodeUtf8(std::string_view s, std::size_t i, char32_t& cp) {
  const auto b = [&](std::size_t k) { return static_cast<unsigned char>(s[i + k]); };
  const unsigned char lead = b(0);
  std::size_t n;
  char32_t min;
  if (lead >= 0xC2 && lead <= 0xDF) {
    n = 2, cp = lead & 0x1F, min = 0x80;
  } else if (lead >= 0xE0 && lead <= 0xEF) {
    n = 3, cp = lead & 0x0F, min = 0x800;
  } else if (lead >= 0xF0 && lead <= 0xF4) {
    n = 4, cp = lead & 0x07, min = 0x10000;
  } else {
    return 0;
  }
  if (i + n > s.size()) return 0;
  for (std::size_t k = 1; k < n; ++k) {
    if ((b(k) & 0xC0) != 0x80) return 0;
    cp = (cp << 6) | (b(k) & 0x3F);
  }
  if (cp < min || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return 0;
  return n;
}

enum class State { Normal, Comment, Basic, Literal, MultiBasic, MultiLiteral };

}  // namespace

std::optional<UnsafeCodePoint> findUnsafeCodePoint(std::string_view s) {
  State state = State::Normal;
  int line = 1, column = 1;
  // After a backslash in a multi-line basic string: the next code point is classified;
  // after a line-ending backslash, every one up to the first that is not whitespace.
  bool after_backslash = false, continuing = false;
  // Outside strings: the parser scans a bare value (a number, date, boolean…) from its
  // first character to the next space, tab, newline, ',', ']', '}' or '#', reading
  // quotes on the way as plain characters; a quote opens a string only where a key or a
  // value starts.
  bool bare = false;        // inside such a bare value
  bool value_next = false;  // a value may start here (after '=', in an array, after a date)
  std::vector<char> open;   // '[' (array) and '{' (inline table) of the values being read
  std::size_t i = 0;
  if (s.starts_with("\xEF\xBB\xBF")) i = 3;  // the parser skips a leading BOM
  const auto quotes = [&](char q) {
    std::size_t n = 0;
    while (i + n < s.size() && s[i + n] == q) ++n;
    return n;
  };
  while (i < s.size()) {
    const char c = s[i];
    const auto u = static_cast<unsigned char>(c);
    if (u >= 0x80) {
      char32_t cp = 0;
      const std::size_t n = decodeUtf8(s, i, cp);
      if (n == 0) {  // not UTF-8: the parser's reader rejects it before classifying it
        ++i;
        continue;
      }
      const bool in_string = state == State::MultiBasic && (after_backslash || continuing);
      if (state == State::Normal || in_string) return UnsafeCodePoint{i, line, column, cp, in_string};
      after_backslash = continuing = false;
      i += n;
      ++column;
      continue;
    }
    std::size_t step = 1;
    switch (state) {
      case State::Normal:
        if (bare && (c == ',' || c == ']' || c == '}')) bare = false;  // the value ends here
        if (c == ' ' || c == '\t' || c == '\r' || c == '\n') {
          // A space may go on a date as a date-time ("1979-05-27 07:32:00"): what follows
          // is scanned as a value again. A new line outside brackets starts a key.
          if (bare && c != '\n' && c != '\r') value_next = true;
          if (c == '\n' && open.empty()) value_next = false;
          bare = false;
        } else if (c == '#') {
          state = State::Comment;
          bare = false;
        } else if (bare) {
          // part of the bare value, quotes included
        } else if (c == '"' || c == '\'') {
          const bool multi = quotes(c) >= 3;
          if (c == '"')
            state = multi ? State::MultiBasic : State::Basic;
          else
            state = multi ? State::MultiLiteral : State::Literal;
          step = multi ? 3 : 1;
          value_next = false;
        } else if (c == '=') {
          value_next = true;
        } else if (c == '[') {
          if (value_next) open.push_back('[');  // an array (else a table header)
        } else if (c == '{') {
          open.push_back('{');
          value_next = false;  // a key comes first
        } else if (c == ']' || c == '}') {
          if (!open.empty()) open.pop_back();
          value_next = false;
        } else if (c == ',') {
          value_next = !open.empty() && open.back() == '[';
        } else if (value_next) {
          bare = true;  // the first character of a bare value
          value_next = false;
        }
        break;
      case State::Comment:
        if (c == '\n') {
          state = State::Normal;
          if (open.empty()) value_next = false;  // a new line outside brackets starts a key
        }
        break;
      case State::Basic:
        if (c == '\\' && i + 1 < s.size() && s[i + 1] != '\n') {
          step = 2;  // an escaped character (it cannot end the string)
        } else if (c == '"' || c == '\n') {
          state = State::Normal;
        }
        break;
      case State::Literal:
        if (c == '\'' || c == '\n') state = State::Normal;
        break;
      case State::MultiBasic: {
        const bool space = c == ' ' || c == '\t' || c == '\r' || c == '\n';
        if (after_backslash) {
          // The escaped character; whitespace makes it a line-ending backslash.
          after_backslash = false;
          continuing = space;
          break;
        }
        if (continuing) {
          if (space) break;
          continuing = false;
        }
        if (c == '\\') {
          after_backslash = true;
        } else if (c == '"' && quotes('"') >= 3) {
          // Up to two quotes may stand next to the closing delimiter.
          step = std::min<std::size_t>(quotes('"'), 5);
          state = State::Normal;
        }
        break;
      }
      case State::MultiLiteral:
        if (c == '\'' && quotes('\'') >= 3) {
          step = std::min<std::size_t>(quotes('\''), 5);
          state = State::Normal;
        }
        break;
    }
    for (std::size_t k = 0; k < step && i < s.size(); ++k, ++i) {
      if (s[i] == '\n') {
        ++line;
        column = 1;
      } else {
        ++column;
      }
    }
  }
  return std::nullopt;
}

}  // namespace taxidyn::config
