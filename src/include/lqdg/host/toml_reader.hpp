// The one strict TOML reader of the project, for the rig configuration (config_toml.cpp) and
// the SIL scenarios (sil/scenario.cpp).
//
// A configuration or a scenario is the record of an experiment, so a typo must stop the
// program rather than run the rig with a default: every table refuses keys it does not know
// (naming the valid ones), every value is type-checked, required keys and tables must be there,
// and every error has one format,
//   file:line:col: dotted.key: reason      (file: dotted.key: reason where TOML has no position)
// with the position of the offending value (of the table, for a missing key). Every value read
// is remembered with its position, so a check made after reading (lqdg::validate() names a
// dotted key) reports at the value's line too: TomlDocument::fail_at().
//
// Use: parse a document, then read tables with TomlTable; each read returns false once the
// document has failed (the first error is kept), so reads chain with &&.
//
//   Result<TomlDocument> doc = TomlDocument::parse(text, "rig.toml");
//   TomlTable rig = doc->root().table("rig", Need::required);
//   double ixx = 0;
//   if (!rig.only({"ixx", ...}) || !rig.number("ixx", ixx, Need::required, "kg m^2")) ...
//   if (doc->failed()) return doc->error();
//
// toml++ throws on syntax errors; parse() catches them. Nothing else here throws.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <initializer_list>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <string_view>

#include <toml++/toml.h>

#include "lqdg/host/result.hpp"

namespace lqdg::host {

enum class Need : std::uint8_t { required, optional };

class TomlTable;

/// One parsed TOML document: its root table, its first error, and where each value read came
/// from.
class TomlDocument {
 public:
  /// Parses `text`; `source_name` (a file name) starts every message. A syntax error is
  /// `file:line:col: TOML syntax error: what`.
  static Result<TomlDocument> parse(std::string_view text, std::string_view source_name);

  TomlDocument(TomlDocument&&) noexcept = default;
  TomlDocument& operator=(TomlDocument&&) noexcept = default;

  /// The root table (dotted key "").
  [[nodiscard]] TomlTable root();

  [[nodiscard]] bool failed() const { return !error_.empty(); }
  /// The first error (meaningful only when failed()).
  [[nodiscard]] Error error() const { return Error{error_}; }
  [[nodiscard]] const std::string& source_name() const { return source_; }

  /// Records `file:line:col: key: reason` at the position of the value read for `key`
  /// (or at `fallback_key`'s, or without a position); always false.
  bool fail_at(std::string_view key, std::string_view reason);
  /// Records `file:line:col: key: reason` at `where` (nullptr: no position); always false.
  bool fail(const toml::source_region* where, std::string_view key, std::string_view reason);

 private:
  friend class TomlTable;
  TomlDocument(std::string source, std::unique_ptr<toml::table> root)
      : source_(std::move(source)), root_(std::move(root)) {}
  [[nodiscard]] std::string location(const toml::source_region* r) const;
  void remember(const std::string& key, const toml::source_region& where);

  std::string source_;
  std::unique_ptr<toml::table> root_;  // stable address for the tables handed out
  std::string error_;
  std::map<std::string, toml::source_region, std::less<>> locations_;
};

/// One table of a TomlDocument (possibly absent: an optional table that is not there reads as
/// empty, every optional key keeps its default and every required key is missing).
class TomlTable {
 public:
  /// This table's dotted key ("" for the root, "design.game.roll", "disturbance[2]").
  [[nodiscard]] const std::string& key() const { return key_; }
  /// The dotted key of the entry `name` of this table.
  [[nodiscard]] std::string key_of(std::string_view name) const;
  [[nodiscard]] bool present() const { return table_ != nullptr; }
  [[nodiscard]] bool has(std::string_view name) const;
  [[nodiscard]] bool ok() const { return !doc_->failed(); }

  /// Refuses any key not in `allowed`, naming the valid ones.
  bool only(std::initializer_list<std::string_view> allowed);

  /// The sub-table `name`; a missing required one is an error ("add a [key] section").
  [[nodiscard]] TomlTable table(std::string_view name, Need need);
  /// Every table of the array of tables `[[name]]`, in order (keys "name[i]"); `each` returns
  /// false to stop (after recording an error).
  bool tables(std::string_view name, const std::function<bool(TomlTable&)>& each);

  /// A number (TOML float, or integer converted to double); `what` names its unit or meaning
  /// in the messages ("kg m^2", "a weight").
  bool number(std::string_view name, double& out, Need need, std::string_view what);
  /// An integer (no float, no string) that fits T.
  bool integer(std::string_view name, int& out, Need need, std::string_view what);
  bool integer(std::string_view name, std::int64_t& out, Need need, std::string_view what);
  /// An integer >= 0.
  bool integer(std::string_view name, std::uint64_t& out, Need need, std::string_view what);
  /// A TOML boolean (true / false).
  bool boolean(std::string_view name, bool& out, Need need, std::string_view what);
  bool string(std::string_view name, std::string& out, Need need, std::string_view what);
  /// A string that is one of `names`; its index goes to `index`. `noun` names the kind of value.
  bool choice(std::string_view name, std::span<const char* const> names, std::size_t& index,
              Need need, std::string_view noun);
  /// An array of exactly `out.size()` numbers, laid out as `layout` says ("[roll, pitch, yaw]");
  /// `element` names one entry in the messages.
  bool numbers(std::string_view name, std::span<double> out, Need need, std::string_view layout,
               std::string_view element);
  bool integers(std::string_view name, std::span<int> out, Need need, std::string_view layout,
                std::string_view element);
  /// An array of strings (any length, up to `max_items`), each one of `names`: the indices.
  bool choices(std::string_view name, std::span<const char* const> names, std::size_t max_items,
               std::function<void(std::size_t)> each, Need need, std::string_view noun);

  /// Records `file:line:col: key: reason` at the entry `name` (or at this table when it is not
  /// there); always false.
  bool fail(std::string_view name, std::string_view reason);

 private:
  friend class TomlDocument;
  TomlTable(TomlDocument& doc, const toml::table* t, std::string key)
      : doc_(&doc), table_(t), key_(std::move(key)) {}

  /// The node `name`, or nullptr; false when it is missing but required (error recorded).
  /// `add_hint` is the value shown in "add 'name = <hint>' (note) to [table]".
  bool lookup(std::string_view name, Need need, std::string_view add_hint,
              const toml::node*& node, std::string_view note = {});
  bool to_double(const toml::node& n, const std::string& key, std::string_view what,
                 double& out);
  bool to_int64(const toml::node& n, const std::string& key, std::string_view what,
                std::int64_t& out);
  template <typename T>
  bool array_of(std::string_view name, std::span<T> out, Need need, std::string_view layout,
                std::string_view element);

  TomlDocument* doc_;
  const toml::table* table_;  // nullptr: absent
  std::string key_;
};

/// "a, b, c" — or with quotes, "\"a\", \"b\"".
[[nodiscard]] std::string list_of(std::span<const char* const> names, bool quoted);

}  // namespace lqdg::host
