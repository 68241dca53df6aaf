// The text of a Boost.ProgramOptions error, safe for any user input.
#pragma once

#include <boost/program_options/errors.hpp>

#include <string>

namespace gdem_cli {

namespace detail {
/// Boost's error text with its placeholders filled in one pass over the template: Boost rescans
/// what it inserts, so a value or key holding the placeholder it fills (such as "%value%" or
/// "%canonical_option%") would be expanded forever.
class option_error_text : public boost::program_options::error_with_option_name {
public:
  explicit option_error_text(const boost::program_options::error_with_option_name& e)
      : boost::program_options::error_with_option_name(e) {}
  std::string prefix() const { return get_canonical_option_prefix(); }

protected:
  void substitute_placeholders(const std::string& error_template) const override {
    auto subs = m_substitutions;
    subs["canonical_option"] = get_canonical_option_name();
    subs["prefix"] = get_canonical_option_prefix();
    std::string t = error_template;
    for (const auto& [name, from_to] : m_substitution_defaults) {
      const auto s = subs.find(name);
      if (s == subs.end() || s->second.empty())
        for (auto pos = t.find(from_to.first); pos != std::string::npos;
             pos = t.find(from_to.first, pos + from_to.second.size()))
          t.replace(pos, from_to.first.size(), from_to.second);
    }
    m_message.clear();
    for (std::size_t i = 0; i < t.size();) {
      const auto end = t[i] == '%' ? t.find('%', i + 1) : std::string::npos;
      const auto it =
          end == std::string::npos ? subs.end() : subs.find(t.substr(i + 1, end - i - 1));
      if (it == subs.end()) {
        m_message += t[i++];
      } else {
        m_message += it->second;
        i = end + 1;
      }
    }
  }
};
} // namespace detail

/// e.what(), but never expanding user text; an ambiguous option lists what it matches.
inline std::string message(const boost::program_options::error& e) {
  namespace po = boost::program_options;
  const auto* named = dynamic_cast<const po::error_with_option_name*>(&e);
  if (!named)
    return e.what();
  const detail::option_error_text t(*named);
  std::string text = t.what();
  if (const auto* a = dynamic_cast<const po::ambiguous_option*>(&e)) {
    std::string alts;
    for (const auto& x : a->alternatives())
      alts += (alts.empty() ? "'" : ", '") + t.prefix() + x + "'";
    if (!alts.empty())
      text += " and matches " + alts;
  }
  return text;
}

} // namespace gdem_cli
