#include "app/cli_reference.h"

namespace loupe::app {
namespace {

void walk(const CLI::App& app, const std::string& path, std::vector<CommandNode>& out) {
  out.push_back({path, &app});
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App* s) { return !s->get_name().empty(); })) {
    if (sub->get_group().empty()) continue;  // hidden
    walk(*sub, path + " " + sub->get_name(), out);
  }
}

}  // namespace

std::vector<CommandNode> command_tree(const CLI::App& root, const std::string& root_name) {
  std::vector<CommandNode> out;
  walk(root, root_name, out);
  return out;
}

std::vector<const CLI::Option*> named_options(const CLI::App& app) {
  std::vector<const CLI::Option*> out;
  for (const CLI::Option* o : app.get_options([](const CLI::Option* o) { return o->nonpositional(); })) {
    out.push_back(o);
  }
  for (const CLI::App* group : app.get_subcommands([](const CLI::App* s) { return s->get_name().empty(); })) {
    for (const CLI::Option* o : named_options(*group)) out.push_back(o);
  }
  return out;
}

}  // namespace loupe::app
