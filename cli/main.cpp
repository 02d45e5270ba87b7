// cagebake: one command line, one subcommand per job (docs/cli.md).
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <new>

#include "cagebake/grids/atomic_file.h"
#include "cagebake/grids/error.h"
#include "cli_support.h"

namespace {

int report(const cagebake::Error& e) {
  std::cerr << "cagebake: error: " << (e.file().empty() ? "" : e.file() + ": ") << e.what() << "\n";
  if (!e.hint().empty()) std::cerr << "hint: " << e.hint() << "\n";
  return static_cast<int>(e.code());
}

// A deliberate internal failure for testing exit code 70 (docs/cli.md, "Testing hooks").
void maybeInjectFault() {
  const char* fault = std::getenv("CAGEBAKE_INJECT_FAULT");
  if (fault && std::strcmp(fault, "internal") == 0) throw std::logic_error("injected internal fault");
}

}  // namespace

int main(int argc, char** argv) {
  // Ctrl-C or kill during a bake or a write leaves no temporary file behind.
  cagebake::removeTemporariesOnSignals();
  CLI::App app{"cagebake: cage-based deformation (harmonic, mean value and Green coordinates)", "cagebake"};
  app.set_version_flag("--version", std::string("cagebake ") + CAGEBAKE_VERSION);
  // The subcommand count is checked after parsing: CLI11's own check would run first and
  // hide the name of an unknown option or subcommand.
  app.require_subcommand(0, 1);
  int exitCode = 0;
  cagebake::cli::registerBind(app, exitCode);
  cagebake::cli::registerDeform(app, exitCode);
  cagebake::cli::registerInfo(app, exitCode);
  cagebake::cli::registerBake(app, exitCode);
  cagebake::cli::registerVerify(app, exitCode);
  try {
    maybeInjectFault();
    app.parse(argc, argv);
    if (app.get_subcommands().empty())
      throw CLI::ParseError("a subcommand is required: bind, deform, info or verify", CLI::ExitCodes::RequiredError);
    return exitCode;
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "cagebake: error: " << e.what() << "\n"
              << "hint: run 'cagebake --help' or 'cagebake <subcommand> --help'\n";
    return static_cast<int>(cagebake::ExitCode::Usage);
  } catch (const cagebake::Error& e) {
    return report(e);
  } catch (const std::bad_alloc&) {
    std::cerr << "cagebake: error: out of memory\nhint: lower --max-memory to get an estimate before allocating\n";
    return static_cast<int>(cagebake::ExitCode::Resources);
  } catch (const std::exception& e) {
    std::cerr << "cagebake: error: internal error: " << e.what() << " (a bug: please report it)\n";
    return static_cast<int>(cagebake::ExitCode::Internal);
  }
}
