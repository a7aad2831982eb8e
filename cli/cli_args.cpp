#include "cli/cli_args.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace mepack::cli {

namespace {

std::vector<std::string> splitNames(const std::string& names) {
  std::vector<std::string> out;
  std::stringstream ss(names);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(item);
  return out;
}

std::string formatDouble(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%g", v);
  return buffer;
}

}  // namespace

ArgParser::ArgParser(std::string command, std::string summary, std::string usage)
    : command_(std::move(command)), summary_(std::move(summary)), usage_(std::move(usage)) {}

void ArgParser::group(const std::string& title) { current_group_ = title; }

void ArgParser::flag(const std::string& names, bool* target, const std::string& help) {
  options_.push_back({splitNames(names), Kind::Flag, target, "", help, *target ? "on" : "off", current_group_});
}

void ArgParser::option(const std::string& names, std::string* target, const std::string& metavar,
                       const std::string& help, const std::string& default_text) {
  std::string shown = !default_text.empty() ? default_text : (target->empty() ? "none" : *target);
  options_.push_back({splitNames(names), Kind::String, target, metavar, help, shown, current_group_});
}

void ArgParser::option(const std::string& names, int* target, const std::string& metavar, const std::string& help,
                       int min, int max) {
  Option o{splitNames(names), Kind::Int, target, metavar, help, std::to_string(*target), current_group_};
  o.min = min, o.max = max;
  options_.push_back(std::move(o));
}

void ArgParser::option(const std::string& names, double* target, const std::string& metavar, const std::string& help,
                       double min, double max) {
  Option o{splitNames(names), Kind::Double, target, metavar, help, formatDouble(*target), current_group_};
  o.min = min, o.max = max;
  options_.push_back(std::move(o));
}

void ArgParser::positional(std::vector<std::string>* target, const std::string& metavar, size_t max_count) {
  positional_ = target;
  positional_metavar_ = metavar;
  positional_max_ = max_count;
}

bool ArgParser::parse(int argc, char** argv, int first) {
  error_.clear();
  help_requested_ = false;
  for (int i = first; i < argc; ++i) {
    std::string arg = argv[i];
    if (arg == "-h" || arg == "--help") {
      help_requested_ = true;
      return true;
    }
    if (arg.size() > 1 && arg[0] == '-') {
      // --name=value is accepted too.
      std::string value;
      bool has_inline = false;
      if (size_t eq = arg.find('='); arg.rfind("--", 0) == 0 && eq != std::string::npos) {
        value = arg.substr(eq + 1);
        arg = arg.substr(0, eq);
        has_inline = true;
      }
      const Option* found = nullptr;
      for (const Option& o : options_)
        for (const std::string& n : o.names)
          if (n == arg) found = &o;
      if (!found) {
        error_ = "unknown option '" + arg + "'";
        return false;
      }
      if (found->kind == Kind::Flag) {
        if (has_inline) {
          error_ = "option '" + arg + "' takes no value";
          return false;
        }
        *static_cast<bool*>(found->target) = true;
        continue;
      }
      if (!has_inline) {
        if (i + 1 >= argc) {
          error_ = "option '" + arg + "' needs a value (" + found->metavar + ")";
          return false;
        }
        value = argv[++i];
      }
      if (found->kind == Kind::String) {
        *static_cast<std::string*>(found->target) = value;
        continue;
      }
      char* end = nullptr;
      errno = 0;
      double number = std::strtod(value.c_str(), &end);
      bool bad = value.empty() || *end != '\0' || errno != 0 || !std::isfinite(number);
      if (found->kind == Kind::Int && number != std::floor(number)) bad = true;
      if (bad || number < found->min || number > found->max) {
        error_ = "option '" + arg + "': '" + value + "' is not a " + (found->kind == Kind::Int ? "whole number" : "number") +
                 " in " + formatDouble(found->min) + ".." + formatDouble(found->max);
        return false;
      }
      if (found->kind == Kind::Int)
        *static_cast<int*>(found->target) = int(number);
      else
        *static_cast<double*>(found->target) = number;
      continue;
    }
    if (!positional_ || positional_->size() >= positional_max_) {
      error_ = "unexpected argument '" + arg + "'";
      return false;
    }
    positional_->push_back(arg);
  }
  return true;
}

int ArgParser::parseOrExit(int argc, char** argv, int first) {
  if (!parse(argc, argv, first)) {
    std::fprintf(stderr, "mepack %s: %s (see mepack %s --help)\n", command_.c_str(), error_.c_str(), command_.c_str());
    return kExitUsage;
  }
  if (help_requested_) {
    std::fputs(help().c_str(), stdout);
    return kExitOk;
  }
  return -1;
}

std::string ArgParser::help() const {
  std::ostringstream out;
  out << "Usage: mepack " << command_ << " " << (usage_.empty() ? "[options]" : usage_) << "\n\n" << summary_ << "\n";
  std::vector<std::string> groups;
  for (const Option& o : options_) {
    bool seen = false;
    for (const std::string& g : groups) seen = seen || g == o.group;
    if (!seen) groups.push_back(o.group);
  }
  for (const std::string& g : groups) {
    out << "\n" << (g.empty() ? "Options" : g) << ":\n";
    for (const Option& o : options_) {
      if (o.group != g) continue;
      std::string left = "  ";
      for (size_t k = 0; k < o.names.size(); ++k) left += (k ? ", " : "") + o.names[k];
      if (!o.metavar.empty()) left += " " + o.metavar;
      std::string right = o.help;
      right += o.default_text == "required" ? " (required)" : " (default: " + o.default_text + ")";
      if (left.size() < 26)
        out << left << std::string(26 - left.size(), ' ') << right << "\n";
      else
        out << left << "\n" << std::string(26, ' ') << right << "\n";
    }
  }
  out << "\n" << "  -h, --help" << std::string(26 - 12, ' ') << "show this help\n";
  out << "\nExit codes: 0 ok, 1 bad input or failed write, 2 usage error.\n";
  return out.str();
}

void addCommonArgs(ArgParser& args, CommonArgs& common, bool with_output, bool with_report) {
  args.group("Input/output");
  args.option("-i", &common.input, "FILE", "input model (.gltf, .glb, .obj, .ifc)", "required");
  if (with_output) args.option("-o", &common.output, "FILE", "output model (.glb or .gltf with a .bin beside it)", "required");
  if (with_report) args.option("-r", &common.report, "FILE", "write a JSON report of what each stage did", "none");
  args.flag("-v", &common.verbose, "print what happens (warnings, counts, times) to stderr");
}

void printError(const std::string& message) { std::fprintf(stderr, "mepack: %s\n", message.c_str()); }

}  // namespace mepack::cli
