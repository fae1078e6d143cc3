#pragma once
// Reference texts generated from the command line itself (CLI11's tree of subcommands and
// options), so they can never disagree with it: a bash completion script and a man page. The
// build writes both into the install tree (src/app/CMakeLists.txt); `loupe completion` prints the
// script for a build that is not installed.
#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace loupe::app {

// One named command of the tree: its words from the root ("loupe calib intrinsics"), the app.
struct CommandNode {
  std::string path;
  const CLI::App* app = nullptr;
};

// Every visible named command, depth first, the root first. Hidden ones (empty group) are left out.
std::vector<CommandNode> command_tree(const CLI::App& root, const std::string& root_name = "loupe");

// The options of a command, including those of its option groups (nameless sub-apps), without
// the positionals.
std::vector<const CLI::Option*> named_options(const CLI::App& app);

// A bash script that completes subcommands, options and, after an option that takes a value,
// file names: `source <(loupe completion)` or installed as share/bash-completion/completions/loupe.
std::string bash_completion_script(const CLI::App& root);

// A man page (roff, section 1) of every command with its options, version in the footer.
std::string man_page(const CLI::App& root);

// Adds `loupe completion` (visible) and the hidden `loupe man-page` the build uses. Call after
// every other command has been added: they describe the whole tree.
void add_reference_commands(CLI::App& app);

}  // namespace loupe::app
