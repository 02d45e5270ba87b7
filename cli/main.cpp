// cagebake: one command line, one subcommand per job (docs/cli.md).
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <iostream>
#include <new>

#include "cagebake/grids/atomic_file.h"
#include "cagebake/grids/error.h"
#include "cli_support.h"

namespace {

int report(const cagebake::Error& e) {
  std::cerr << "cagebake: error: " << (e.file().empty() ? "" : e.file() + ": ") << e.what() << "\n";
  const std::string hint = cagebake::cli::hintWithFlags(e);
  if (!hint.empty()) std::cerr << "hint: " << hint << "\n";
  return static_cast<int>(e.code());
}

constexpr const char* kOutOfMemory =
    "cagebake: error: out of memory\nhint: lower --max-memory to get an estimate before allocating\n";

// No allocation here: memory may be short.
[[noreturn]] void internal(const char* what) {
  std::fputs("cagebake: error: internal error: ", stderr);
  for (const char* c = what; *c; ++c)  // one line: control bytes shown as '?'
    std::fputc(static_cast<unsigned char>(*c) < 0x20 ? '?' : *c, stderr);
  std::fputs(" (a bug: please report it)\n", stderr);
  std::_Exit(static_cast<int>(cagebake::ExitCode::Internal));
}

[[noreturn]] void outOfMemory() {
  std::fputs(kOutOfMemory, stderr);
  std::_Exit(static_cast<int>(cagebake::ExitCode::Resources));
}

// Exceptions no try block sees: one thrown by a library's start-up code before main (OpenVDB's
// logger, log4cplus, starts its threads there) or escaping a worker thread. Reported like the
// ones main catches, then exit (69 or 70) instead of abort(); temporaries are removed first.
[[noreturn]] void terminateHandler() {
  cagebake::removeTemporariesNow();
  try {
    if (const std::exception_ptr e = std::current_exception()) std::rethrow_exception(e);
  } catch (const std::exception& e) {
    if (cagebake::isOutOfResources(e)) outOfMemory();
    internal(e.what());
  } catch (...) {
  }
  // No exception in flight: the runtime may have failed to allocate one (__cxa_allocate_exception
  // terminates when memory is exhausted, as in a library's start-up under a tight address-space
  // limit). If a 1 MiB allocation fails too, that is what happened.
  if (void* probe = std::malloc(std::size_t(1) << 20)) std::free(probe);
  else outOfMemory();
  internal("unexpected termination");
}

void installTerminateHandler() { std::set_terminate(terminateHandler); }

// Runs before any shared library's initialisers (.preinit_array), so it covers theirs too.
__attribute__((section(".preinit_array"), used)) void (*const kInstallTerminateHandler)() = installTerminateHandler;

// A deliberate internal failure for testing exit code 70 (docs/cli.md, "Testing hooks").
void maybeInjectFault() {
  const char* fault = std::getenv("CAGEBAKE_INJECT_FAULT");
  if (fault && std::strcmp(fault, "internal") == 0) throw std::logic_error("injected internal fault");
}

}  // namespace

int main(int argc, char** argv) {
  // Ctrl-C or kill during a bake or a write leaves no temporary file behind.
  cagebake::removeTemporariesOnSignals();
  // A write over the file-size limit (ulimit -f) fails with EFBIG, which every writer reports as
  // exit 73 with its temporary removed, instead of SIGXFSZ killing the process mid-write.
  std::signal(SIGXFSZ, SIG_IGN);
  CLI::App app{"cagebake: cage-based deformation (harmonic, mean value and Green coordinates)", "cagebake"};
  app.set_version_flag("--version", std::string("cagebake ") + CAGEBAKE_VERSION);
  // The subcommand count is checked after parsing: CLI11's own check would run first and
  // hide the name of an unknown option or subcommand.
  app.require_subcommand(0, 1);
  int exitCode = 0;
  cagebake::cli::registerBind(app, exitCode);
  cagebake::cli::registerDeform(app, exitCode);
  cagebake::cli::registerExport(app, exitCode);
  cagebake::cli::registerInfo(app, exitCode);
  cagebake::cli::registerBake(app, exitCode);
  cagebake::cli::registerVerify(app, exitCode);
  cagebake::cli::registerMerge(app, exitCode);
  cagebake::cli::registerPlan(app, exitCode);
  try {
    maybeInjectFault();
    app.parse(argc, argv);
    if (app.get_subcommands().empty())
      throw CLI::ParseError("a subcommand is required: bake, bind, deform, export, info, verify, merge or plan", CLI::ExitCodes::RequiredError);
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
  } catch (const std::exception& e) {
    if (cagebake::isOutOfResources(e)) {  // memory, or a thread that could not start
      std::cerr << kOutOfMemory;
      return static_cast<int>(cagebake::ExitCode::Resources);
    }
    std::cerr << "cagebake: error: internal error: " << e.what() << " (a bug: please report it)\n";
    return static_cast<int>(cagebake::ExitCode::Internal);
  }
}
