#include "toml_guard.hpp"

#include <algorithm>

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

// In valid TOML a quote opens a string only right after one of these. After anything
// else (`1"..."`) the parser is still scanning a bare value, up to ~126 characters to
// the next space, ',', ']', '}' or '#', and classifies what follows the quote too.
bool opensString(char prev) {
  switch (prev) {
    case ' ': case '\t': case '\r': case '\n': case '=': case '[': case '{': case ',': case '.':
      return true;
    default:
      return false;
  }
}

}  // namespace

std::optional<UnsafeCodePoint> findUnsafeCodePoint(std::string_view s) {
  State state = State::Normal;
  int line = 1, column = 1;
  // After a backslash in a multi-line basic string: the next code point is classified;
  // after a line-ending backslash, every one up to the first that is not whitespace.
  bool after_backslash = false, continuing = false;
  char prev = '\n';  // the byte before the current one (start of text: a line start)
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
        prev = c;
        ++i;
        continue;
      }
      const bool in_string = state == State::MultiBasic && (after_backslash || continuing);
      if (state == State::Normal || in_string) return UnsafeCodePoint{i, line, column, cp, in_string};
      after_backslash = continuing = false;
      prev = s[i + n - 1];
      i += n;
      ++column;
      continue;
    }
    std::size_t step = 1;
    switch (state) {
      case State::Normal:
        if (c == '#') {
          state = State::Comment;
        } else if ((c == '"' || c == '\'') && opensString(prev)) {
          const bool multi = quotes(c) >= 3;
          if (c == '"')
            state = multi ? State::MultiBasic : State::Basic;
          else
            state = multi ? State::MultiLiteral : State::Literal;
          step = multi ? 3 : 1;
        }
        break;
      case State::Comment:
        if (c == '\n') state = State::Normal;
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
      prev = s[i];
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
