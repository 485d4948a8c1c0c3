#pragma once
// One table of a TOML config, read key by key with errors that name the key
// (header-only: include it only from the translation units that see toml++,
// the config readers). Every key read is remembered, so that finish() can
// refuse the first key nobody asked for: a typo never falls back to a
// default silently. Messages are one line: "<source>: <label> <key> <what>".
#include <toml++/toml.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <set>
#include <string>

#include "selfcharge/core/error.hpp"
#include "selfcharge/core/format.hpp"

namespace selfcharge {

class TomlTable {
 public:
  // label: how the table is named in messages (e.g. "[run]"); unknown_hint:
  // appended in parentheses to the unknown-key message (where the keys are listed).
  TomlTable(const toml::table* t, std::string label, std::string source, std::string unknown_hint = "")
      : t_(t), label_(std::move(label)), source_(std::move(source)), hint_(std::move(unknown_hint)) {}

  const toml::node* get(const std::string& key) {
    used_.insert(key);
    return t_ ? t_->get(key) : nullptr;
  }
  bool has(const std::string& key) const { return t_ && t_->contains(key); }
  const std::string& label() const { return label_; }
  const std::string& source() const { return source_; }

  [[noreturn]] void bad(const std::string& key, const std::string& what) const {
    throw InputError(one_line(source_ + ": " + label_ + " " + key + " " + what));
  }

  // A number (integer or float literal), finite.
  void number(const std::string& key, double& out) {
    const toml::node* n = get(key);
    if (!n) return;
    if (auto i = n->as_integer()) out = static_cast<double>(i->get());
    else if (auto f = n->as_floating_point()) out = f->get();
    else bad(key, "must be a number");
    if (!std::isfinite(out)) bad(key, "must be finite");
  }
  void integer(const std::string& key, int& out, long long lo = 0, long long hi = 2000000000) {
    const toml::node* n = get(key);
    if (!n) return;
    auto i = n->as_integer();
    if (!i) bad(key, "must be an integer");
    if (i->get() < lo || i->get() > hi)
      bad(key, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    out = static_cast<int>(i->get());
  }
  void uint64(const std::string& key, std::uint64_t& out) {
    const toml::node* n = get(key);
    if (!n) return;
    auto i = n->as_integer();
    if (!i || i->get() < 0) bad(key, "must be a non-negative integer");
    out = static_cast<std::uint64_t>(i->get());
  }
  void boolean(const std::string& key, bool& out) {
    const toml::node* n = get(key);
    if (!n) return;
    auto b = n->as_boolean();
    if (!b) bad(key, "must be true or false");
    out = b->get();
  }
  // True when the key is present.
  bool string(const std::string& key, std::string& out) {
    const toml::node* n = get(key);
    if (!n) return false;
    auto s = n->as_string();
    if (!s) bad(key, "must be a string");
    out = s->get();
    return true;
  }
  template <std::size_t N>
  void numbers(const std::string& key, std::array<double, N>& out) {
    const toml::node* n = get(key);
    if (!n) return;
    auto a = n->as_array();
    const std::string what = "must be an array of " + std::to_string(N) + " numbers";
    if (!a || a->size() != N) bad(key, what);
    for (std::size_t k = 0; k < N; ++k) {
      const toml::node& e = *a->get(k);
      if (auto i = e.as_integer()) out[k] = static_cast<double>(i->get());
      else if (auto f = e.as_floating_point()) out[k] = f->get();
      else bad(key, what);
      if (!std::isfinite(out[k])) bad(key, what + ", finite");
    }
  }
  // Throws on the first key that was never asked for.
  void finish() const {
    if (!t_) return;
    for (const auto& [k, v] : *t_) {
      (void)v;
      const std::string key(k.str());
      if (!used_.count(key))
        throw InputError(one_line(source_ + ": unknown key " + label_ + " " + key +
                                  (hint_.empty() ? std::string() : " (" + hint_ + ")")));
    }
  }

 private:
  const toml::table* t_;
  std::string label_, source_, hint_;
  std::set<std::string> used_;
};

}  // namespace selfcharge
