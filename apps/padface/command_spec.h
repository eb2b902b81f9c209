#pragma once
// The heavy subcommands' command lines, as data, for the padface front.
//
// padface-full registers every subcommand with CLI11 (names, values, what is
// required, what needs or excludes what, help text). At build time it writes
// that registration out (`padface-full --list-commands FILE`, WriteCommandSpec)
// as C++ initialisers; the front (main.cc, PADFACE_FRONT) compiles them in and
// rebuilds the same command lines with AddSpecCommands, without the
// callbacks, value types or validators that need the heavy libraries. So the
// front parses a heavy command's arguments itself: an unknown or misspelt
// option, a missing value, a missing required option, options that exclude
// each other and `--help` are answered in a few milliseconds with padface-full's
// words; a command line that parses is exec'd as padface-full, which
// converts and checks the values (numbers, ranges, files) as before.
//
// What the front cannot see: the values' types and validators, and checks
// made in callbacks. A command line with two errors, one of each kind, may be
// reported by its structural error where padface-full would name the value.

#include <algorithm>
#include <cstddef>
#include <functional>
#include <set>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace padface::app {

struct SpecCommand {
  int parent;  // index into the command table, -1 for a top-level command
  const char* name;
  const char* description;
  const char* footer;
  const char* group;
  int require_subcommand_min;
  int require_subcommand_max;
  bool fallthrough;
  bool allow_extras;
  bool prefix_command;
  bool positionals_at_end;
};

struct SpecOption {
  int command;        // index into the command table
  const char* names;  // as CLI11 takes them: "-o,--output", "input"
  const char* description;
  const char* type_name;  // as help shows it (with the validators' text)
  const char* default_str;
  const char* group;
  int type_size_min;
  int type_size_max;  // 0 for a flag not bound to a variable
  int expected_min;
  int expected_max;  // 0 for a flag
  bool required;
  int multi_option_policy;  // CLI::MultiOptionPolicy
  bool allow_extra_args;
  const char* needs;        // first names, ',' separated
  const char* excludes;
};

namespace spec_internal {

inline void WriteQuoted(std::ostream& out, const std::string& s) {
  out << '"';
  for (const char ch : s) {
    if (ch == '"' || ch == '\\') {
      out << '\\' << ch;
    } else if (ch == '\n') {
      out << "\\n";
    } else {
      out << ch;
    }
  }
  out << '"';
}

inline std::string OptionNames(const CLI::Option& opt) {
  // CLI11's own list, with a flag's "{value}" (--no-x{false}), for every
  // option help shows; a hidden one (no group) from its names.
  if (!opt.get_group().empty()) return opt.get_name(true, true);
  std::vector<std::string> names;
  for (const std::string& s : opt.get_snames()) names.push_back("-" + s);
  for (const std::string& l : opt.get_lnames()) names.push_back("--" + l);
  if (opt.get_positional()) names.push_back(opt.get_name(true, false));
  return CLI::detail::join(names, ",");
}

// The name needs/excludes refer to an option by: its first, without a
// flag's "{value}".
inline std::string FirstName(const std::string& names) {
  const std::string first = CLI::detail::split(names, ',').front();
  return first.substr(0, first.find('{'));
}

inline std::string FirstNames(const std::set<CLI::Option*>& options) {
  std::vector<std::string> names;
  for (const CLI::Option* o : options) names.push_back(FirstName(OptionNames(*o)));
  std::sort(names.begin(), names.end());
  return CLI::detail::join(names, ",");
}

inline void WriteCommand(const CLI::App& app, int parent, int* next_index,
                         std::ostream& commands, std::ostream& options) {
  const int index = (*next_index)++;
  commands << "{" << parent << ", ";
  WriteQuoted(commands, app.get_name());
  commands << ", ";
  WriteQuoted(commands, app.get_description());
  commands << ", ";
  WriteQuoted(commands, app.get_footer());
  commands << ", ";
  WriteQuoted(commands, app.get_group());
  commands << ", " << app.get_require_subcommand_min() << ", " << app.get_require_subcommand_max()
           << ", " << app.get_fallthrough() << ", " << app.get_allow_extras() << ", "
           << app.get_prefix_command() << ", " << app.get_positionals_at_end() << "},\n";
  for (const CLI::Option* opt : app.get_options()) {
    if (opt == app.get_help_ptr() || opt == app.get_help_all_ptr()) continue;
    options << "{" << index << ", ";
    WriteQuoted(options, OptionNames(*opt));
    options << ", ";
    WriteQuoted(options, opt->get_description());
    options << ", ";
    WriteQuoted(options, opt->get_type_name());
    options << ", ";
    WriteQuoted(options, opt->get_default_str());
    options << ", ";
    WriteQuoted(options, opt->get_group());
    options << ", " << opt->get_type_size_min() << ", " << opt->get_type_size_max() << ", "
            << opt->get_expected_min() << ", " << opt->get_expected_max() << ", "
            << opt->get_required() << ", " << static_cast<int>(opt->get_multi_option_policy())
            << ", " << opt->get_allow_extra_args() << ", ";
    WriteQuoted(options, FirstNames(opt->get_needs()));
    options << ", ";
    WriteQuoted(options, FirstNames(opt->get_excludes()));
    options << "},\n";
  }
  for (const CLI::App* sub : app.get_subcommands({}))
    WriteCommand(*sub, index, next_index, commands, options);
}

}  // namespace spec_internal

// Writes the subcommands of `app` (and theirs) except those named in `skip`
// as two initialiser lists, the commands then the options, separated by a
// line "#else" so that one file serves both tables (see main.cc).
inline void WriteCommandSpec(const CLI::App& app, const std::vector<std::string>& skip,
                             std::ostream& out) {
  std::ostringstream commands, options;
  int next_index = 0;
  for (const CLI::App* sub : app.get_subcommands({})) {
    if (std::find(skip.begin(), skip.end(), sub->get_name()) != skip.end()) continue;
    spec_internal::WriteCommand(*sub, -1, &next_index, commands, options);
  }
  out << "#ifdef PADFACE_SPEC_COMMANDS\n"
      << commands.str() << "#else\n"
      << options.str() << "#endif\n";
}

// Adds the commands of the tables to `app`, each top-level one with
// `on_parsed` as its callback (runs when its command line parsed).
template <std::size_t kCommands, std::size_t kOptions>
void AddSpecCommands(CLI::App& app, const SpecCommand (&commands)[kCommands],
                                       const SpecOption (&options)[kOptions],
                                       const std::function<void()>& on_parsed) {
  std::vector<CLI::App*> apps(kCommands, nullptr);
  for (std::size_t i = 0; i < kCommands; ++i) {
    const SpecCommand& c = commands[i];
    CLI::App* parent = c.parent < 0 ? &app : apps.at(static_cast<std::size_t>(c.parent));
    CLI::App* sub = parent->add_subcommand(c.name, c.description);
    sub->footer(c.footer);
    sub->group(c.group);
    sub->require_subcommand(c.require_subcommand_min, c.require_subcommand_max);
    sub->fallthrough(c.fallthrough);
    sub->allow_extras(c.allow_extras);
    sub->prefix_command(c.prefix_command);
    sub->positionals_at_end(c.positionals_at_end);
    if (c.parent < 0) sub->callback(on_parsed);
    apps[i] = sub;
  }
  for (const SpecOption& o : options) {
    CLI::App* sub = apps.at(static_cast<std::size_t>(o.command));
    const std::string description = o.description;
    CLI::Option* opt = nullptr;
    if (o.type_size_max == 0 || o.expected_max == 0) {  // a flag (bound or not)
      opt = sub->add_flag(o.names, description);
    } else {
      opt = sub->add_option(o.names, CLI::callback_t{}, description);
      opt->type_size(o.type_size_min, o.type_size_max);
      opt->expected(o.expected_min, o.expected_max);
    }
    opt->allow_extra_args(o.allow_extra_args);
    opt->type_name(o.type_name);
    opt->default_str(o.default_str);
    opt->group(o.group);
    opt->required(o.required);
    opt->multi_option_policy(static_cast<CLI::MultiOptionPolicy>(o.multi_option_policy));
  }
  // Needs and excludes name options of the same command, so all of them exist
  // by now.
  for (const SpecOption& o : options) {
    CLI::App* sub = apps.at(static_cast<std::size_t>(o.command));
    CLI::Option* opt = sub->get_option(spec_internal::FirstName(o.names));
    for (const std::string& n : CLI::detail::split(o.needs, ','))
      if (!n.empty()) opt->needs(sub->get_option(n));
    for (const std::string& n : CLI::detail::split(o.excludes, ','))
      if (!n.empty()) opt->excludes(sub->get_option(n));
  }
}

}  // namespace padface::app
