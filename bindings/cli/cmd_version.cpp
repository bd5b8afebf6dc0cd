// geom version: the same as --version, as a subcommand (scripts like both).
#include <iostream>

#include <geom/core/version.hpp>

#include "cli.hpp"

void register_version(CLI::App& app, cli::Context& ctx) {
  auto* sub = app.add_subcommand("version", "Print library and dependency versions");
  sub->callback([&ctx] {
    ctx.action = [&ctx] {
      if (ctx.json) {
        std::cout << "{\"libgeom\": \"" << geom::version() << "\"}\n";
      } else {
        std::cout << geom::build_info();
      }
      return cli::kOk;
    };
  });
}
