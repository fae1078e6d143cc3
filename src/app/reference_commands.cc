// `loupe completion` and the hidden `loupe man-page`: the generated references, on stdout or into
// --out (the build writes both into the install tree that way).
#include <iostream>
#include <memory>

#include "app/cli_reference.h"
#include "core/json_reader.h"

namespace loupe::app {
namespace {

void emit(const std::string& text, const std::string& out) {
  if (out.empty()) {
    std::cout << text;
  } else {
    write_file_atomically(out, text);
  }
}

}  // namespace

void add_reference_commands(CLI::App& app) {
  auto completion_out = std::make_shared<std::string>();
  CLI::App* completion = app.add_subcommand(
      "completion", "Print a bash completion script for loupe (source <(loupe completion); installed packages have it)");
  completion->add_option("--out", *completion_out, "Write it into this file instead");
  completion->callback([&app, completion_out] { emit(bash_completion_script(app), *completion_out); });

  auto man_out = std::make_shared<std::string>();
  CLI::App* man = app.add_subcommand("man-page", "Print loupe(1) in roff (the build installs it)");
  man->add_option("--out", *man_out, "Write it into this file instead");
  man->group("");  // hidden: for the build, not the operator
  man->callback([&app, man_out] { emit(man_page(app), *man_out); });
}

}  // namespace loupe::app
