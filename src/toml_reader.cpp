// The strict TOML reader (lqdg/host/toml_reader.hpp): one error format for every TOML input.
#include "lqdg/host/toml_reader.hpp"

#include "lqdg/host/text_format.hpp"

#include <exception>
#include <limits>
#include <type_traits>
#include <utility>

namespace lqdg::host {
namespace {

std::string_view type_name(toml::node_type t) {
  switch (t) {
    case toml::node_type::none: return "nothing";
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a floating-point number";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::date: return "a date";
    case toml::node_type::time: return "a time";
    case toml::node_type::date_time: return "a date-time";
  }
  return "an unknown TOML type";
}

std::string dotted(std::string_view prefix, std::string_view name) {
  std::string s;
  s.reserve(prefix.size() + 1 + name.size());
  if (!prefix.empty()) {
    s.append(prefix);
    s.push_back('.');
  }
  s.append(name);
  return s;
}

/// Where and why `text` cannot be given to toml++ 3.3, found by a lexical scan before it sees
/// it: a dotted key (`a.b.c = 1`, `[a.b.c]`) of more than kMaxKeyParts parts, or arrays and
/// inline tables nested more than kMaxBrackets deep (toml++ builds and destroys nested tables
/// recursively, so a key of 300,000 parts, 600 KB, overflowed the stack; it limits nested
/// values, 256, but not dotted keys); and the non-ASCII characters that toml++ 3.3 meets with
/// undefined behaviour (see below).
struct Nesting {
  std::size_t offset = 0;
  const char* reason = nullptr;
};
constexpr int kMaxKeyParts = 64;
constexpr int kMaxBrackets = 64;

Nesting nesting_problem(std::string_view text) {
  enum class In : std::uint8_t { normal, comment, basic, literal, ml_basic, ml_literal };
  In in = In::normal;
  int dots = 0, brackets = 0;
  bool after_part = false, after_dot = false, in_bare = false;
  const auto bare = [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
           c == '_' || c == '-';
  };
  const auto starts = [&](std::size_t i, const char* three) {
    return text.substr(i, 3) == std::string_view(three, 3);
  };
  const auto part_done = [&]() {  // a key part (bare or quoted) just ended
    if (!after_dot) dots = 0;
    after_dot = false;
    after_part = true;
  };
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    switch (in) {
      case In::comment:
        if (c == '\n') in = In::normal;
        continue;
      case In::basic:
        if (c == '\\') {
          ++i;
        } else if (c == '"' || c == '\n') {
          in = In::normal;
          part_done();
        }
        continue;
      case In::literal:
        if (c == '\'' || c == '\n') {
          in = In::normal;
          part_done();
        }
        continue;
      case In::ml_basic:
        if (c == '\\') {
          // toml++ 3.3 (Debian 12) classifies the character after a backslash, and the first
          // one after a line-ending backslash's line break, with a function that reaches
          // __builtin_unreachable for many non-ASCII characters (marzer/tomlplusplus#190):
          // undefined behaviour, found by tests/fuzz/fuzz_toml.cpp. Refused here instead.
          std::size_t j = i + 1;
          while (j < text.size() && (text[j] == ' ' || text[j] == '\t' || text[j] == '\r' ||
                                     text[j] == '\n')) {
            ++j;
          }
          if (j < text.size() && static_cast<unsigned char>(text[j]) >= 0x80U) {
            return {j, j == i + 1 ? "a backslash before a non-ASCII character in a multi-line "
                                    "string (not a TOML escape)"
                                  : "a non-ASCII character right after a line-ending backslash "
                                    "in a multi-line string, which this system's TOML library "
                                    "(toml++ 3.3) mishandles; begin the continued text with an "
                                    "ASCII character"};
          }
          ++i;
        } else if (starts(i, "\"\"\"")) {
          in = In::normal;
          i += 2;
          part_done();
        }
        continue;
      case In::ml_literal:
        if (starts(i, "'''")) {
          in = In::normal;
          i += 2;
          part_done();
        }
        continue;
      case In::normal: break;
    }
    if (static_cast<unsigned char>(c) >= 0x80U && !(i == 0 && text.substr(0, 3) == "\xEF\xBB\xBF")) {
      // Never valid TOML 1.0 (bare keys are ASCII), and toml++ 3.3 reaches undefined
      // behaviour classifying some of them as whitespace or not (marzer/tomlplusplus#295).
      return {i, "a non-ASCII character outside a string or a comment (TOML allows them only "
                 "in strings and comments)"};
    }
    if (i == 0 && text.substr(0, 3) == "\xEF\xBB\xBF") {  // a UTF-8 byte order mark
      i += 2;
      continue;
    }
    if (bare(c)) {
      if (!in_bare) {
        in_bare = true;
        if (!after_dot) dots = 0;
        after_dot = false;
        after_part = false;
      }
      continue;
    }
    if (in_bare) {
      in_bare = false;
      after_part = true;
    }
    if (c == ' ' || c == '\t') continue;
    if (c == '.' && after_part) {
      after_part = false;
      after_dot = true;
      if (++dots >= kMaxKeyParts) {
        return {i, "a dotted key of more than 64 parts; nothing in a configuration or a "
                   "scenario is nested that deep"};
      }
      continue;
    }
    const bool key_continues = after_dot;  // a quoted part may follow a dot: "a"."b"
    after_part = after_dot = false;
    if (c == '"' || c == '\'') {
      after_dot = key_continues;
    } else {
      dots = 0;
    }
    if (c == '#') {
      in = In::comment;
    } else if (c == '"') {
      in = starts(i, "\"\"\"") ? In::ml_basic : In::basic;
      if (in == In::ml_basic) i += 2;
    } else if (c == '\'') {
      in = starts(i, "'''") ? In::ml_literal : In::literal;
      if (in == In::ml_literal) i += 2;
    } else if (c == '[' || c == '{') {
      if (++brackets > kMaxBrackets) {
        return {i, "arrays or inline tables nested more than 64 deep; nothing in a "
                   "configuration or a scenario is nested that deep"};
      }
    } else if ((c == ']' || c == '}') && brackets > 0) {
      --brackets;
    }
  }
  return {};
}

/// How a table is named in a message: "[rig]", "[disturbance[2]]", "the top level".
/// open + text + close, appended to one string: `"[" + std::string(text) + "]"` trips GCC 12's
/// false -Wrestrict at -O2 (GCC bug 105329), a warning the release presets would print.
std::string enclosed(std::string_view open, std::string_view text, std::string_view close) {
  std::string s;
  s.reserve(open.size() + text.size() + close.size());
  s += open;
  s += text;
  s += close;
  return s;
}

std::string section_of(std::string_view key) {
  return key.empty() ? std::string("the top level") : enclosed("[", key, "]");
}

}  // namespace

std::string list_of(std::span<const char* const> names, bool quoted) {
  std::string s;
  for (const char* n : names) {
    if (!s.empty()) s += ", ";
    if (quoted) s += '"';
    s += n;
    if (quoted) s += '"';
  }
  return s;
}

// ---- TomlDocument -----------------------------------------------------------------------------

Result<TomlDocument> TomlDocument::parse(std::string_view text, std::string_view source_name) {
  if (const Nesting n = nesting_problem(text); n.reason != nullptr) {
    std::size_t line = 1, col = 1;
    for (std::size_t i = 0; i < n.offset; ++i) {
      if (text[i] == '\n') {
        ++line;
        col = 1;
      } else {
        ++col;
      }
    }
    return lqdg::host::error(std::string(source_name) + ":" + std::to_string(line) + ":" +
                             std::to_string(col) + ": " + n.reason);
  }
  try {
    auto root = std::make_unique<toml::table>(toml::parse(text, source_name));
    return TomlDocument(std::string(source_name), std::move(root));
  } catch (const toml::parse_error& e) {
    TomlDocument tmp(std::string(source_name), nullptr);
    std::string msg = tmp.location(&e.source());
    msg += ": TOML syntax error: ";
    msg += bounded_message(e.description());  // (it may quote a long token)
    return lqdg::host::error(std::move(msg));
  } catch (const std::exception& e) {
    return lqdg::host::error(std::string(source_name) + ": cannot parse: " + e.what());
  }
}

TomlTable TomlDocument::root() { return TomlTable(*this, root_.get(), ""); }

std::string TomlDocument::location(const toml::source_region* r) const {
  std::string s = source_;
  if (r != nullptr && r->begin.line > 0) {
    s += ':';
    s += std::to_string(r->begin.line);
    s += ':';
    s += std::to_string(r->begin.column);
  }
  return s;
}

void TomlDocument::remember(const std::string& key, const toml::source_region& where) {
  locations_.insert_or_assign(key, where);
}

bool TomlDocument::fail(const toml::source_region* where, std::string_view key,
                        std::string_view reason) {
  if (!error_.empty()) return false;  // the first error is the one reported
  error_ = location(where);
  error_ += ": ";
  if (!key.empty()) {
    error_.append(key);
    error_ += ": ";
  }
  error_.append(reason);
  return false;
}

bool TomlDocument::fail_at(std::string_view key, std::string_view reason) {
  // "design.game.roll.q[2]" was remembered as is; a check that names a whole array
  // ("design.game.roll.q") or a table finds the value or its first element.
  auto it = locations_.find(key);
  if (it == locations_.end()) it = locations_.lower_bound(key);
  const bool near = it != locations_.end() && it->first.compare(0, key.size(), key) == 0;
  return fail(near ? &it->second : nullptr, key, reason);
}

// ---- TomlTable --------------------------------------------------------------------------------

std::string TomlTable::key_of(std::string_view name) const { return dotted(key_, name); }

bool TomlTable::has(std::string_view name) const {
  return table_ != nullptr && table_->get(name) != nullptr;
}

bool TomlTable::fail(std::string_view name, std::string_view reason) {
  const toml::node* n = table_ != nullptr ? table_->get(name) : nullptr;
  const toml::source_region* where =
      n != nullptr ? &n->source() : (table_ != nullptr ? &table_->source() : nullptr);
  return doc_->fail(where, key_of(name), reason);
}

bool TomlTable::only(std::initializer_list<std::string_view> allowed) {
  if (!ok()) return false;
  if (table_ == nullptr) return true;
  for (auto&& [k, v] : *table_) {
    bool known = false;
    for (std::string_view a : allowed) known = known || k.str() == a;
    if (known) continue;
    std::string valid;
    for (std::string_view a : allowed) {
      if (!valid.empty()) valid += ", ";
      valid.append(a);
    }
    const bool is_table = v.is_table() || v.is_array_of_tables();
    return doc_->fail(&k.source(), key_of(quoted_prefix(k.str())),
                      std::string(is_table ? "unknown table" : "unknown key") + " (valid in " +
                          section_of(key_) + ": " + valid + ")");
  }
  return true;
}

bool TomlTable::lookup(std::string_view name, Need need, std::string_view add_hint,
                       const toml::node*& node, std::string_view note) {
  node = table_ != nullptr ? table_->get(name) : nullptr;
  if (node != nullptr || need == Need::optional) return true;
  const toml::source_region* where = table_ != nullptr ? &table_->source() : nullptr;
  std::string reason = "missing required key";
  if (!add_hint.empty()) {
    reason += "; add '";
    reason.append(name);
    reason += " = ";
    reason.append(add_hint);
    reason += "' to ";
    reason += section_of(key_);
    if (!note.empty()) {
      reason += " (";
      reason.append(note);
      reason += ")";
    }
  }
  return doc_->fail(where, key_of(name), reason);
}

TomlTable TomlTable::table(std::string_view name, Need need) {
  const std::string key = key_of(name);
  if (!ok()) return TomlTable(*doc_, nullptr, key);
  const toml::node* node = table_ != nullptr ? table_->get(name) : nullptr;
  if (node == nullptr) {
    if (need == Need::required) {
      // A missing top-level table has no position worth naming (the root "starts" at 1:1).
      doc_->fail(table_ != nullptr && !key_.empty() ? &table_->source() : nullptr, key,
                 "missing required table; add a [" + key + "] section");
    }
    return TomlTable(*doc_, nullptr, key);
  }
  const toml::table* t = node->as_table();
  if (t == nullptr) {
    doc_->fail(&node->source(), key,
               "expected a table [" + key + "], got " + std::string(type_name(node->type())));
    return TomlTable(*doc_, nullptr, key);
  }
  doc_->remember(key, t->source());
  return TomlTable(*doc_, t, key);
}

bool TomlTable::tables(std::string_view name, const std::function<bool(TomlTable&)>& each) {
  if (!ok()) return false;
  const toml::node* node = table_ != nullptr ? table_->get(name) : nullptr;
  if (node == nullptr) return true;
  const std::string key = key_of(name);
  const std::string expected = "expected [[" + key + "]] tables, got ";
  const toml::array* arr = node->as_array();
  if (arr == nullptr) {
    return doc_->fail(&node->source(), key, expected + std::string(type_name(node->type())));
  }
  for (std::size_t i = 0; i < arr->size(); ++i) {
    const toml::node& e = *arr->get(i);
    const std::string ki = key + "[" + std::to_string(i) + "]";
    const toml::table* t = e.as_table();
    if (t == nullptr) return doc_->fail(&e.source(), ki, expected + std::string(type_name(e.type())));
    doc_->remember(ki, t->source());
    TomlTable sub(*doc_, t, ki);
    if (!each(sub) || !ok()) return false;
  }
  return true;
}

bool TomlTable::to_double(const toml::node& n, const std::string& key, std::string_view what,
                          double& out) {
  doc_->remember(key, n.source());
  if (const auto* f = n.as_floating_point()) {
    out = f->get();
    return true;
  }
  if (const auto* i = n.as_integer()) {
    out = static_cast<double>(i->get());
    return true;
  }
  std::string reason =
      "expected a number (" + std::string(what) + "), got " + std::string(type_name(n.type()));
  if (n.is_string()) reason += "; write it without quotes, e.g. 0.5 or 1e-3";
  return doc_->fail(&n.source(), key, reason);
}

bool TomlTable::to_int64(const toml::node& n, const std::string& key, std::string_view what,
                         std::int64_t& out) {
  doc_->remember(key, n.source());
  if (const auto* i = n.as_integer()) {
    out = i->get();
    return true;
  }
  std::string reason =
      "expected an integer (" + std::string(what) + "), got " + std::string(type_name(n.type()));
  if (n.is_floating_point()) reason += "; write it without a decimal point, e.g. 10";
  if (n.is_string()) reason += "; write it without quotes, e.g. 10";
  return doc_->fail(&n.source(), key, reason);
}

bool TomlTable::number(std::string_view name, double& out, Need need, std::string_view what) {
  if (!ok()) return false;
  const toml::node* n = nullptr;
  if (!lookup(name, need, enclosed("<", what, ">"), n)) return false;
  return n == nullptr || to_double(*n, key_of(name), what, out);
}

bool TomlTable::integer(std::string_view name, std::int64_t& out, Need need,
                        std::string_view what) {
  if (!ok()) return false;
  const toml::node* n = nullptr;
  if (!lookup(name, need, enclosed("<", what, ">"), n)) return false;
  return n == nullptr || to_int64(*n, key_of(name), what, out);
}

bool TomlTable::integer(std::string_view name, int& out, Need need, std::string_view what) {
  std::int64_t v = out;
  if (!integer(name, v, need, what)) return false;
  if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max()) {
    return fail(name, "integer out of range (" + std::string(what) + "), got " + std::to_string(v));
  }
  out = static_cast<int>(v);
  return true;
}

bool TomlTable::integer(std::string_view name, std::uint64_t& out, Need need,
                        std::string_view what) {
  std::int64_t v = 0;
  const bool present = has(name);
  if (!integer(name, v, need, what)) return false;
  if (!present) return true;
  if (v < 0) return fail(name, "must be >= 0 (" + std::string(what) + "), got " + std::to_string(v));
  out = static_cast<std::uint64_t>(v);
  return true;
}

bool TomlTable::string(std::string_view name, std::string& out, Need need,
                       std::string_view what) {
  if (!ok()) return false;
  const toml::node* n = nullptr;
  if (!lookup(name, need, enclosed("\"<", what, ">\""), n)) return false;
  if (n == nullptr) return true;
  doc_->remember(key_of(name), n->source());
  const auto* s = n->as_string();
  if (s == nullptr) {
    return doc_->fail(&n->source(), key_of(name),
                      "expected a string (" + std::string(what) + "), got " +
                          std::string(type_name(n->type())));
  }
  out = s->get();
  return true;
}

bool TomlTable::boolean(std::string_view name, bool& out, Need need, std::string_view what) {
  if (!ok()) return false;
  const toml::node* n = nullptr;
  if (!lookup(name, need, "true", n)) return false;
  if (n == nullptr) return true;
  doc_->remember(key_of(name), n->source());
  const auto* b = n->as_boolean();
  if (b == nullptr) {
    return doc_->fail(&n->source(), key_of(name),
                      "expected true or false (" + std::string(what) + "), got " +
                          std::string(type_name(n->type())));
  }
  out = b->get();
  return true;
}

bool TomlTable::choice(std::string_view name, std::span<const char* const> names,
                       std::size_t& index, Need need, std::string_view noun) {
  if (!ok()) return false;
  const std::string valid = list_of(names, true);
  const toml::node* n = nullptr;
  if (!lookup(name, need, names.empty() ? "" : enclosed("\"", names[0], "\""), n,
              "valid values: " + valid)) {
    return false;
  }
  if (n == nullptr) return true;
  const std::string key = key_of(name);
  doc_->remember(key, n->source());
  const auto* s = n->as_string();
  if (s == nullptr) {
    return doc_->fail(&n->source(), key,
                      "expected a string (one of " + valid + "), got " +
                          std::string(type_name(n->type())));
  }
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (s->get() == names[i]) {
      index = i;
      return true;
    }
  }
  return doc_->fail(&n->source(), key,
                    "unknown " + std::string(noun) + " '" + quoted_prefix(s->get()) +
                        "'; valid values are " +
                        valid);
}

bool TomlTable::choices(std::string_view name, std::span<const char* const> names,
                        std::size_t max_items, std::function<void(std::size_t)> each, Need need,
                        std::string_view noun) {
  if (!ok()) return false;
  const std::string valid = list_of(names, true);
  const toml::node* n = nullptr;
  if (!lookup(name, need, enclosed("[", valid, "]"), n)) return false;
  if (n == nullptr) return true;
  const std::string key = key_of(name);
  doc_->remember(key, n->source());
  const toml::array* arr = n->as_array();
  if (arr == nullptr) {
    return doc_->fail(&n->source(), key,
                      "expected an array of " + std::string(noun) + " names (" + valid +
                          "), got " + std::string(type_name(n->type())));
  }
  if (arr->size() > max_items) {
    return doc_->fail(&n->source(), key,
                      "expected at most " + std::to_string(max_items) + " entries, got " +
                          std::to_string(arr->size()));
  }
  for (std::size_t i = 0; i < arr->size(); ++i) {
    const toml::node& e = *arr->get(i);
    const std::string ki = key + "[" + std::to_string(i) + "]";
    const auto* s = e.as_string();
    std::size_t found = names.size();
    for (std::size_t k = 0; s != nullptr && k < names.size(); ++k) {
      if (s->get() == names[k]) found = k;
    }
    if (found == names.size()) {
      return doc_->fail(&e.source(), ki,
                        "expected one of " + valid + ", got " +
                            (s != nullptr ? "'" + quoted_prefix(s->get()) + "'"
                                          : std::string(type_name(e.type()))));
    }
    each(found);
  }
  return true;
}

template <typename T>
bool TomlTable::array_of(std::string_view name, std::span<T> out, Need need,
                         std::string_view layout, std::string_view element) {
  if (!ok()) return false;
  const std::size_t count = out.size();
  const std::string key = key_of(name);
  const std::string expected = "an array of " + std::to_string(count) +
                               (std::is_same_v<T, int> ? " integers " : " numbers ") +
                               std::string(layout);
  const toml::node* n = nullptr;
  if (!lookup(name, need, "[...]", n, expected)) return false;
  if (n == nullptr) return true;
  const toml::array* arr = n->as_array();
  if (arr == nullptr) {
    return doc_->fail(&n->source(), key,
                      "expected " + expected + ", got " + std::string(type_name(n->type())));
  }
  if (arr->size() != count) {
    return doc_->fail(&n->source(), key,
                      "expected " + expected + ", got " + std::to_string(arr->size()) +
                          (arr->size() == 1 ? " entry" : " entries") + "; give exactly " +
                          std::to_string(count));
  }
  doc_->remember(key, n->source());
  for (std::size_t i = 0; i < count; ++i) {
    const std::string ki = key + "[" + std::to_string(i) + "]";
    if constexpr (std::is_same_v<T, int>) {
      std::int64_t v = 0;
      if (!to_int64(*arr->get(i), ki, element, v)) return false;
      if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max()) {
        return doc_->fail(&arr->get(i)->source(), ki,
                          "integer out of range (" + std::string(element) + "), got " +
                              std::to_string(v));
      }
      out[i] = static_cast<int>(v);
    } else {
      if (!to_double(*arr->get(i), ki, element, out[i])) return false;
    }
  }
  return true;
}

bool TomlTable::numbers(std::string_view name, std::span<double> out, Need need,
                        std::string_view layout, std::string_view element) {
  return array_of(name, out, need, layout, element);
}

bool TomlTable::integers(std::string_view name, std::span<int> out, Need need,
                         std::string_view layout, std::string_view element) {
  return array_of(name, out, need, layout, element);
}

}  // namespace lqdg::host
