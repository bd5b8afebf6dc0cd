// geom: the libgeom command-line tool. Subcommands are registered from
// cmd_*.cpp (see CMakeLists.txt); this file holds only the common frame.
#include <csignal>
#include <cstdio>
#include <exception>
#include <iostream>

#include <CLI/CLI.hpp>
#include <geom/core/error.hpp>
#include <geom/core/version.hpp>

#include "cli.hpp"

#define LIBGEOM_CLI_COMMAND(name) void register_##name(CLI::App&, cli::Context&);
#include "commands.inc"
#undef LIBGEOM_CLI_COMMAND

int main(int argc, char** argv) {
  // A file-size limit (ulimit -f) must fail the write (EFBIG: an error
  // message, the temporary file removed) rather than kill the process with
  // the temporary file left behind; Python does the same.
  std::signal(SIGXFSZ, SIG_IGN);
  CLI::App app{"geom: mesh, check, convert and render geometry with libgeom"};
  app.set_version_flag("--version", [] { return geom::build_info(); },
                       "Print the library version and the versions of its dependencies");
  cli::Context ctx;
  app.add_flag("-q,--quiet", ctx.quiet, "No progress bar and no summary line");
  app.add_flag("--json", ctx.json, "Print a machine-readable JSON report on stdout");
  app.require_subcommand(0, 1);
#define LIBGEOM_CLI_COMMAND(name) register_##name(app, ctx);
#include "commands.inc"
#undef LIBGEOM_CLI_COMMAND
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    // CLI11 returns 0 for --help/--version and its own codes for errors;
    // every usage error leaves with the documented status 2.
    return rc == 0 ? cli::kOk : cli::kUsage;
  }
  if (!ctx.action) {
    std::cout << app.help();
    return cli::kOk;
  }
  try {
    return ctx.action();
  } catch (const geom::Error& e) {
    if (e.code() == geom::ErrorCode::Cancelled) {
      std::cerr << "geom: cancelled (Ctrl-C); nothing was written and existing files are untouched\n";
      return cli::kInterrupted;
    }
    std::cerr << "geom: error: " << e.what() << "\n";
    return cli::kFailure;
  } catch (const std::exception& e) {
    std::cerr << "geom: error: " << e.what() << "\n";
    return cli::kFailure;
  }
}
