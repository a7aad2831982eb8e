#include "compare/report_writer.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "compare/io_util.h"

namespace mepack::compare {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

std::string fixed(double v, int digits) {
  if (!std::isfinite(v)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

// Three significant digits, for errors spanning many decades.
std::string sig(double v) {
  if (!std::isfinite(v)) return "n/a";
  if (v == 0) return "0";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

std::string grouped(double v) {
  if (!std::isfinite(v)) return "n/a";
  std::string s = std::to_string(static_cast<long long>(std::llround(v)));
  std::string out;
  int n = 0;
  for (auto it = s.rbegin(); it != s.rend(); ++it) {
    if (n && n % 3 == 0 && *it != '-') out.push_back(',');
    out.push_back(*it);
    ++n;
  }
  return std::string(out.rbegin(), out.rend());
}

std::string percent(double fraction) { return std::isfinite(fraction) ? fixed(fraction * 100, 1) + "%" : "n/a"; }

std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string xmlEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '&': out += "&amp;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string mdEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '|') out += "\\|";
    else if (c == '\n') out += ' ';
    else out += c;
  }
  return out;
}

std::string familyColor(const std::string& family) {
  static const std::map<std::string, std::string> kColors = {
      {"raw", "#7f7f7f"},     {"draco", "#1f77b4"},          {"meshopt", "#2ca02c"},
      {"gltfpack", "#9467bd"}, {"gltf-transform", "#ff7f0e"}, {"mepack", "#d62728"}};
  auto it = kColors.find(family);
  return it == kColors.end() ? "#333333" : it->second;
}

const ContenderResult* findRow(const ModelResult& m, const std::string& name) {
  for (const ContenderResult& c : m.contenders)
    if (c.name == name) return &c;
  return nullptr;
}

std::string status(const ContenderResult& c) {
  if (!c.ok) return "failed: " + c.error;
  std::string s = "ok";
  if (std::isfinite(c.validator_errors) && c.validator_errors != 0)
    s = c.validator_errors < 0 ? "ok (validator could not read it)" : "ok, " + grouped(c.validator_errors) + " validator errors";
  if (!c.decode_error.empty()) s += "; decode: " + c.decode_error;
  return s;
}

double medianOf(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return !std::isfinite(x); }), v.end());
  return median(v);
}

}  // namespace

int bestWithinError(const ModelResult& model, double limit_mm, bool mepack_only) {
  int best = -1;
  for (size_t i = 0; i < model.contenders.size(); ++i) {
    const ContenderResult& c = model.contenders[i];
    if (!c.ok || !std::isfinite(c.hausdorff_mm) || c.hausdorff_mm > limit_mm || !std::isfinite(c.gzip_bytes)) continue;
    if (std::isfinite(c.validator_errors) && c.validator_errors != 0) continue;
    if (mepack_only && !c.is_mepack) continue;
    if (best < 0 || c.gzip_bytes < model.contenders[size_t(best)].gzip_bytes) best = int(i);
  }
  return best;
}

json reportToJson(const HarnessReport& report) {
  json j;
  j["command"] = report.command_line;
  j["machine"] = report.machine;
  j["versions"] = report.versions;
  j["runs"] = report.runs;
  j["total_seconds"] = report.total_seconds;
  j["cpu_seconds"] = report.cpu_seconds;
  j["load_average"] = num(report.load_average);
  j["jobs"] = report.jobs;
  j["repeat_budget_seconds"] = report.repeat_budget_seconds;
  j["surface_metrics"] = report.surface_metrics;
  j["contenders"] = report.contender_names;
  j["models"] = json::array();
  for (const ModelResult& m : report.models) {
    json jm = {{"name", m.name}, {"source", m.source}, {"ok", m.ok}, {"error", m.error}, {"import_seconds", num(m.import_seconds)},
               {"components", num(m.components)}, {"meshes", num(m.meshes)}, {"triangles", num(m.triangles)},
               {"instanced_triangles", num(m.instanced_triangles)}, {"raw_bytes", num(m.raw_bytes)}, {"diagonal_m", num(m.diagonal_m)},
               {"inside_out_meshes", num(m.inside_out_meshes)}, {"inside_out_area_share", num(m.inside_out_area_share)}};
    jm["contenders"] = json::array();
    for (const ContenderResult& c : m.contenders) {
      jm["contenders"].push_back({{"name", c.name}, {"family", c.family}, {"description", c.description}, {"command", c.command},
                                  {"mepack", c.is_mepack}, {"ok", c.ok}, {"error", c.error}, {"notes", c.notes},
                                  {"bytes", num(c.bytes)}, {"gzip_bytes", num(c.gzip_bytes)}, {"ratio_disk", num(c.ratio_disk)},
                                  {"ratio_sent", num(c.ratio_sent)}, {"encode_seconds", num(c.encode_seconds)}, {"encode_runs", num(c.encode_runs)},
                                  {"decode_seconds", num(c.decode_seconds)}, {"decode_error", c.decode_error},
                                  {"hausdorff_mm", num(c.hausdorff_mm)}, {"rms_mm", num(c.rms_mm)},
                                  {"hausdorff_relative", num(c.hausdorff_relative)}, {"rms_relative", num(c.rms_relative)},
                                  {"face_normal_mean_deg", num(c.face_normal_mean_deg)}, {"normal_mean_deg", num(c.normal_mean_deg)},
                                  {"normal_p99_deg", num(c.normal_p99_deg)}, {"normal_max_deg", num(c.normal_max_deg)},
                                  {"surface_note", c.surface_note},
                                  {"stored_triangles", num(c.stored_triangles)}, {"drawn_triangles", num(c.drawn_triangles)},
                                  {"unique_meshes", num(c.unique_meshes)}, {"nodes", num(c.nodes)}, {"draw_calls", num(c.draw_calls)},
                                  {"validator_errors", num(c.validator_errors)}, {"validator_warnings", num(c.validator_warnings)},
                                  {"validator_messages", c.validator_messages}, {"stats", c.stats}});
    }
    j["models"].push_back(jm);
  }
  return j;
}

std::string reportToCsv(const HarnessReport& report) {
  std::ostringstream out;
  out << "model,contender,family,status,bytes,gzip_bytes,ratio_disk,ratio_sent,encode_ms,decode_ms,hausdorff_mm,rms_mm,"
         "hausdorff_rel,rms_rel,face_normal_mean_deg,normal_mean_deg,normal_p99_deg,normal_max_deg,stored_triangles,drawn_triangles,"
         "unique_meshes,nodes,draw_calls,validator_errors,validator_warnings,notes\n";
  auto v = [](double x, int d) { return std::isfinite(x) ? fixed(x, d) : std::string("n/a"); };
  for (const ModelResult& m : report.models)
    for (const ContenderResult& c : m.contenders) {
      std::string notes;
      for (const std::string& n : c.notes) notes += (notes.empty() ? "" : "; ") + n;
      if (!c.surface_note.empty()) notes += (notes.empty() ? "" : "; ") + c.surface_note;
      out << csvField(m.name) << ',' << csvField(c.name) << ',' << c.family << ',' << csvField(status(c)) << ',' << v(c.bytes, 0)
          << ',' << v(c.gzip_bytes, 0) << ',' << v(c.ratio_disk, 4) << ',' << v(c.ratio_sent, 4) << ','
          << v(c.encode_seconds * 1000, 1) << ',' << v(c.decode_seconds * 1000, 2) << ',' << v(c.hausdorff_mm, 4) << ','
          << v(c.rms_mm, 4) << ',' << v(c.hausdorff_relative, 7) << ',' << v(c.rms_relative, 7) << ','
          << v(c.face_normal_mean_deg, 3) << ',' << v(c.normal_mean_deg, 3) << ',' << v(c.normal_p99_deg, 2) << ',' << v(c.normal_max_deg, 2) << ','
          << v(c.stored_triangles, 0) << ',' << v(c.drawn_triangles, 0) << ',' << v(c.unique_meshes, 0) << ',' << v(c.nodes, 0)
          << ',' << v(c.draw_calls, 0) << ',' << v(c.validator_errors, 0) << ',' << v(c.validator_warnings, 0) << ','
          << csvField(notes) << '\n';
    }
  return out.str();
}

// Transmitted bytes (x, log) against symmetric Hausdorff distance (y, log, mm). Rows without
// a surface error are listed under the plot instead of being dropped.
std::string scatterSvg(const ModelResult& model) {
  const double W = 760, H = 460, L = 70, R = 200, T = 40, B = 60;
  std::vector<const ContenderResult*> pts, missing;
  for (const ContenderResult& c : model.contenders) {
    if (c.ok && std::isfinite(c.gzip_bytes) && std::isfinite(c.hausdorff_mm)) pts.push_back(&c);
    else missing.push_back(&c);
  }
  double floor_mm = 1e-3;
  double xmin = 1e300, xmax = 0, ymin = 1e300, ymax = 0;
  for (auto* c : pts) {
    xmin = std::min(xmin, c->gzip_bytes);
    xmax = std::max(xmax, c->gzip_bytes);
    double y = std::max(c->hausdorff_mm, floor_mm);
    ymin = std::min(ymin, y);
    ymax = std::max(ymax, y);
  }
  if (pts.empty()) { xmin = 1e3; xmax = 1e6; ymin = floor_mm; ymax = 10; }
  double lx0 = std::floor(std::log10(xmin)), lx1 = std::ceil(std::log10(xmax));
  double ly0 = std::floor(std::log10(std::min(ymin, 0.1))), ly1 = std::ceil(std::log10(std::max(ymax, 10.0)));
  if (lx1 <= lx0) lx1 = lx0 + 1;
  auto X = [&](double v) { return L + (std::log10(v) - lx0) / (lx1 - lx0) * (W - L - R); };
  auto Y = [&](double v) { return H - B - (std::log10(std::max(v, floor_mm)) - ly0) / (ly1 - ly0) * (H - T - B); };
  std::ostringstream s;
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "\" height=\"" << H + 14 * double(missing.size()) << "\" "
    << "font-family=\"sans-serif\" font-size=\"11\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  s << "<text x=\"" << L << "\" y=\"22\" font-size=\"14\" font-weight=\"bold\">" << xmlEscape(model.name)
    << ": bytes sent (gzip) vs surface error</text>\n";
  for (double e = lx0; e <= lx1; ++e) {
    double x = X(std::pow(10, e));
    s << "<line x1=\"" << x << "\" y1=\"" << T << "\" x2=\"" << x << "\" y2=\"" << H - B << "\" stroke=\"#ddd\"/>\n";
    s << "<text x=\"" << x << "\" y=\"" << H - B + 16 << "\" text-anchor=\"middle\">1e" << int(e) << "</text>\n";
  }
  for (double e = ly0; e <= ly1; ++e) {
    double y = Y(std::pow(10, e));
    s << "<line x1=\"" << L << "\" y1=\"" << y << "\" x2=\"" << W - R << "\" y2=\"" << y << "\" stroke=\"#ddd\"/>\n";
    s << "<text x=\"" << L - 6 << "\" y=\"" << y + 4 << "\" text-anchor=\"end\">" << sig(std::pow(10, e)) << "</text>\n";
  }
  double y1mm = Y(1.0);
  s << "<line x1=\"" << L << "\" y1=\"" << y1mm << "\" x2=\"" << W - R << "\" y2=\"" << y1mm
    << "\" stroke=\"#d62728\" stroke-dasharray=\"4 3\"/>\n<text x=\"" << W - R - 4 << "\" y=\"" << y1mm - 4
    << "\" text-anchor=\"end\" fill=\"#d62728\">1 mm</text>\n";
  s << "<rect x=\"" << L << "\" y=\"" << T << "\" width=\"" << W - L - R << "\" height=\"" << H - T - B
    << "\" fill=\"none\" stroke=\"#333\"/>\n";
  s << "<text x=\"" << (L + W - R) / 2 << "\" y=\"" << H - 18 << "\" text-anchor=\"middle\">bytes after gzip -9 (log)</text>\n";
  s << "<text transform=\"translate(16," << (T + H - B) / 2 << ") rotate(-90)\" text-anchor=\"middle\">Hausdorff distance, mm (log; "
    << sig(floor_mm) << " = lossless)</text>\n";
  for (size_t i = 0; i < pts.size(); ++i) {
    const ContenderResult* c = pts[i];
    double x = X(c->gzip_bytes), y = Y(c->hausdorff_mm);
    std::string col = familyColor(c->family);
    s << "<circle cx=\"" << x << "\" cy=\"" << y << "\" r=\"" << (c->is_mepack ? 6 : 4.5) << "\" fill=\"" << col
      << "\" fill-opacity=\"0.8\"><title>" << xmlEscape(c->name) << ": " << grouped(c->gzip_bytes) << " B, " << sig(c->hausdorff_mm)
      << " mm</title></circle>\n";
    // Legend entry on the right, tied to the point by its number.
    double ly = T + 12 + 14 * double(i);
    s << "<text x=\"" << x + 7 << "\" y=\"" << y + 4 << "\" font-size=\"9\">" << i + 1 << "</text>\n";
    s << "<circle cx=\"" << W - R + 14 << "\" cy=\"" << ly - 4 << "\" r=\"4\" fill=\"" << col << "\"/>\n";
    s << "<text x=\"" << W - R + 22 << "\" y=\"" << ly << "\">" << i + 1 << " " << xmlEscape(c->name) << "</text>\n";
  }
  for (size_t i = 0; i < missing.size(); ++i) {
    const ContenderResult* c = missing[i];
    std::string why = !c->ok ? "failed" : (std::isfinite(c->gzip_bytes) ? "surface error not measured" : "not measured");
    s << "<text x=\"" << L << "\" y=\"" << H + 14 * double(i) << "\" fill=\"#a00\">" << xmlEscape(c->name) << ": " << why
      << "</text>\n";
  }
  s << "</svg>\n";
  return s.str();
}

// Horizontal bars: bytes after gzip per contender as a share of the raw GLB; failed rows say so.
std::string barsSvg(const ModelResult& model) {
  const double W = 760, L = 210, R = 150, T = 40, row = 18;
  double H = T + row * double(model.contenders.size()) + 40;
  double vmax = 0;
  for (const ContenderResult& c : model.contenders)
    if (c.ok && std::isfinite(c.gzip_bytes)) vmax = std::max(vmax, c.gzip_bytes);
  if (vmax <= 0) vmax = 1;
  std::ostringstream s;
  s << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "\" height=\"" << H
    << "\" font-family=\"sans-serif\" font-size=\"11\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  s << "<text x=\"10\" y=\"22\" font-size=\"14\" font-weight=\"bold\">" << xmlEscape(model.name)
    << ": bytes sent (gzip -9); raw GLB = " << grouped(model.raw_bytes) << " B</text>\n";
  for (size_t i = 0; i < model.contenders.size(); ++i) {
    const ContenderResult& c = model.contenders[i];
    double y = T + row * double(i);
    s << "<text x=\"" << L - 6 << "\" y=\"" << y + 12 << "\" text-anchor=\"end\"" << (c.is_mepack ? " font-weight=\"bold\"" : "")
      << ">" << xmlEscape(c.name) << "</text>\n";
    if (!c.ok || !std::isfinite(c.gzip_bytes)) {
      s << "<text x=\"" << L + 4 << "\" y=\"" << y + 12 << "\" fill=\"#a00\">failed: " << xmlEscape(c.error.substr(0, 90))
        << "</text>\n";
      continue;
    }
    double w = c.gzip_bytes / vmax * (W - L - R);
    s << "<rect x=\"" << L << "\" y=\"" << y + 2 << "\" width=\"" << std::max(w, 1.0) << "\" height=\"" << row - 4 << "\" fill=\""
      << familyColor(c.family) << "\"/>\n";
    std::string label = grouped(c.gzip_bytes) + " B (" + percent(c.ratio_sent) + ")";
    if (std::isfinite(c.hausdorff_mm)) label += ", " + sig(c.hausdorff_mm) + " mm";
    s << "<text x=\"" << L + std::max(w, 1.0) + 4 << "\" y=\"" << y + 12 << "\">" << xmlEscape(label) << "</text>\n";
  }
  s << "</svg>\n";
  return s.str();
}

namespace {

void writeModelTable(std::ostringstream& md, const ModelResult& m) {
  md << "| contender | status | bytes | gzip bytes | sent/raw | encode ms | decode ms | Hausdorff mm | RMS mm | Hausdorff/diag | "
        "normal err mean/p99/max deg | stored tris | unique meshes | nodes | draw calls | validator err/warn |\n";
  md << "|---|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|\n";
  for (const ContenderResult& c : m.contenders) {
    md << "| " << (c.is_mepack ? "**" + c.name + "**" : c.name) << " | " << mdEscape(status(c)) << " | " << grouped(c.bytes) << " | "
       << grouped(c.gzip_bytes) << " | " << percent(c.ratio_sent) << " | " << fixed(c.encode_seconds * 1000, 1) << " | "
       << fixed(c.decode_seconds * 1000, 2) << " | " << sig(c.hausdorff_mm) << " | " << sig(c.rms_mm) << " | "
       << sig(c.hausdorff_relative) << " | " << fixed(c.normal_mean_deg, 2) << " / " << fixed(c.normal_p99_deg, 1) << " / "
       << fixed(c.normal_max_deg, 1) << " | "
       << grouped(c.stored_triangles) << " | " << grouped(c.unique_meshes) << " | " << grouped(c.nodes) << " | "
       << grouped(c.draw_calls) << " | " << (std::isfinite(c.validator_errors) ? grouped(c.validator_errors) + " / " + grouped(c.validator_warnings) : "n/a")
       << " |\n";
  }
  std::vector<std::string> notes;
  for (const ContenderResult& c : m.contenders) {
    for (const std::string& n : c.notes) notes.push_back(c.name + ": " + n);
    if (!c.surface_note.empty() && c.ok) notes.push_back(c.name + ": surface error " + c.surface_note);
    if (std::isfinite(c.validator_errors) && c.validator_errors != 0 && !c.validator_messages.empty())
      notes.push_back(c.name + ": validator: " + c.validator_messages[0]);
  }
  if (!notes.empty()) {
    md << "\nNotes:\n";
    for (const std::string& n : notes) md << "- " << mdEscape(n) << "\n";
  }
}

double reduction(double after, double before) {
  return std::isfinite(after) && std::isfinite(before) && before > 0 ? 1 - after / before : NAN;
}

}  // namespace

std::string reportToMarkdown(const HarnessReport& report, const std::string& image_dir) {
  std::ostringstream md;
  md << "# Benchmarks: mepack against Draco, meshoptimizer, gltfpack and glTF-Transform\n\n";
  md << "Generated by `mepack compare` from one run; every number below was measured in that run. "
        "A cell that could not be measured says `n/a`, a contender that failed says `failed` and why.\n\n";
  md << "Command:\n\n```sh\n" << report.command_line << "\n```\n\n";
  md << "Machine: " << report.machine.value("nproc", 0) << " cores (" << report.machine.value("cpu", std::string("?")) << "), "
     << fixed(report.machine.value("memory_gib", 0.0), 1) << " GiB memory, " << report.machine.value("os", std::string("?"))
     << ". Total run time " << fixed(report.total_seconds / 60, 1) << " min wall, " << fixed(report.cpu_seconds / 60, 1)
     << " min CPU (mepack and the peer tools; 1-minute load average at the end " << fixed(report.load_average, 1)
     << " on " << report.machine.value("nproc", 0) << " cores, shared with other work), " << report.jobs
     << " contenders measured at once; timings are medians of up to " << report.runs << " runs (fewer once a row's runs took "
     << fixed(report.repeat_budget_seconds, 1) << " s in total), measured in the same run as the peers "
        "(the machine is shared, so treat them as rough).\n\n";
  md << "Versions:";
  for (auto& [k, v] : report.versions.items()) md << " " << k << " " << (v.is_string() ? v.get<std::string>() : v.dump()) << ";";
  md << "\n\n";
  md << "## How it is measured\n\n"
        "- Every input is converted once with mepack's reader and glTF writer to the **raw baseline** (float32 positions, and "
        "normals where the input has them, no compression, one node per component with its properties in extras). Every contender runs on that same GLB.\n"
        "- **bytes**: the output file; **gzip bytes**: the file after gzip -9 (zlib, in-process), the transmission cost; "
        "**sent/raw**: gzip bytes over the raw GLB's bytes.\n"
        "- **encode ms**: median wall time of producing the output (for CLI tools including process start); **decode ms**: "
        "median time to turn the file's bytes into GPU-ready float arrays in C++ (libdraco 1.5.5 for KHR_draco_mesh_compression, "
        "libmeshoptimizer 0.18 with its filters for EXT_meshopt_compression, KHR_mesh_quantization dequantized, gunzip for .gz); "
        "mepack's own extension with mepack's decoder.\n"
        "- **surface error**: each output is decoded by that same C++ path (compare/gltf_decode.h), the default scene is "
        "flattened to world-space triangles (EXT_mesh_gpu_instancing expanded) and compared with the raw baseline's: symmetric "
        "Hausdorff and RMS distance by area-uniform sampling and a BVH (compare/surface_distance.h), in mm and relative to the "
        "bounding-box diagonal; **normal err** (mean / 99th percentile / max over the output's area samples): angle between "
        "the output's interpolated shading normal at a sample and the baseline's at the nearest baseline point; where "
        "several baseline points are about as near (within 1 mm of the nearest distance: the far side of a thin wall, a "
        "coincident back face of double-sided IFC geometry, overlapping parts) the smallest of their angles counts, so a "
        "real flip still reads 180 but a thin wall does not. A primitive without NORMAL is measured with flat normals, "
        "as glTF requires clients to draw it (the IFC baselines have none, so they are faceted: regenerated smooth "
        "normals on curved parts read as up to half the facet angle; their accuracy against analytic normals is in "
        "docs/normals.md). Both normal errors also count orientation: where the baseline has inside-out meshes (negative "
        "signed volume; each model's line below gives their count and share of the area) and an "
        "output's rigid-motion instancing maps them onto a correctly wound twin, that reads as error although it renders "
        "better.\n"
        "- **stored tris**: triangles the file stores for the meshes nodes reference, each geometry once (meshes that share "
        "their accessors, as mepack's material variants do, count once); **draw calls**: primitives drawn "
        "(an instanced node counts once); **validator**: Khronos glTF-Validator errors / warnings.\n\n";
  if (!report.surface_metrics)
    md << "**Surface error is not measured in this run**: compare/surface_distance.h was not part of the build.\n\n";

  md << "## Fewest bytes sent at a surface error of at most 1 mm\n\n";
  md << "| model | components | raw GLB bytes | best contender (<= 1 mm, 0 validator errors) | its gzip bytes | best mepack | mepack gzip bytes | mepack / best | mepack rank |\n";
  md << "|---|--:|--:|---|--:|---|--:|--:|--:|\n";
  for (const ModelResult& m : report.models) {
    if (!m.ok) {
      md << "| " << m.name << " | n/a | n/a | failed: " << mdEscape(m.error) << " | n/a | n/a | n/a | n/a | n/a |\n";
      continue;
    }
    int best = bestWithinError(m, 1.0), mine = bestWithinError(m, 1.0, true);
    int rank = 0, qualified = 0;
    for (const ContenderResult& c : m.contenders) {
      if (!c.ok || !std::isfinite(c.hausdorff_mm) || c.hausdorff_mm > 1.0) continue;
      if (std::isfinite(c.validator_errors) && c.validator_errors != 0) continue;
      ++qualified;
      if (mine >= 0 && c.gzip_bytes < m.contenders[size_t(mine)].gzip_bytes) ++rank;
    }
    md << "| " << m.name << " | " << grouped(m.components) << " | " << grouped(m.raw_bytes) << " | "
       << (best >= 0 ? m.contenders[size_t(best)].name : std::string("none measured")) << " | "
       << (best >= 0 ? grouped(m.contenders[size_t(best)].gzip_bytes) : "n/a") << " | "
       << (mine >= 0 ? m.contenders[size_t(mine)].name : std::string("none qualifies")) << " | "
       << (mine >= 0 ? grouped(m.contenders[size_t(mine)].gzip_bytes) : "n/a") << " | "
       << (mine >= 0 && best >= 0 ? fixed(m.contenders[size_t(mine)].gzip_bytes / m.contenders[size_t(best)].gzip_bytes, 2) + "x" : "n/a")
       << " | " << (mine >= 0 ? std::to_string(rank + 1) + " of " + std::to_string(qualified) : "n/a") << " |\n";
  }

  // The paper's headline results beside ours.
  md << "\n## The paper's headline results beside ours\n\n";
  md << "| result | paper | ours (this run) |\n|---|---|---|\n";
  std::vector<std::string> presets;
  for (const std::string& n : report.contender_names)
    if (n.rfind("mepack", 0) == 0) presets.push_back(n);
  auto medianOver = [&](const std::string& contender, auto metric) {
    std::vector<double> v;
    for (const ModelResult& m : report.models) {
      const ContenderResult* c = findRow(m, contender);
      if (m.ok && c && c->ok) v.push_back(metric(m, *c));
    }
    return std::make_pair(medianOf(v), v.size());
  };
  auto presetCells = [&](auto metric) {
    std::string cell;
    for (const std::string& p : presets) {
      auto [med, n] = medianOver(p, metric);
      cell += (cell.empty() ? "" : "; ") + p + ": " + (n ? percent(med) + " (median of " + std::to_string(n) + " models)" : "not measurable (failed)");
    }
    return cell.empty() ? std::string("not measurable (no mepack preset ran)") : cell;
  };
  md << "| storage: triangles stored, reduction vs raw | 40-50% less storage (simplification + mapping) | "
     << presetCells([](const ModelResult& m, const ContenderResult& c) {
          const ContenderResult* raw = findRow(m, "raw");
          return reduction(c.stored_triangles, raw ? raw->stored_triangles : NAN);
        })
     << " |\n";
  md << "| storage: bytes on disk, reduction vs raw GLB | 40-50% | "
     << presetCells([](const ModelResult& m, const ContenderResult& c) { return reduction(c.bytes, m.raw_bytes); }) << " |\n";
  md << "| transmission: bytes sent (gzip), reduction vs raw GLB | over 80% | "
     << presetCells([](const ModelResult& m, const ContenderResult& c) { return reduction(c.gzip_bytes, m.raw_bytes); }) << " |\n";
  {
    auto [peer, n] = medianOver("gltf-transform-draco", [](const ModelResult& m, const ContenderResult& c) { return reduction(c.gzip_bytes, m.raw_bytes); });
    md << "| transmission, best-known peer (glTF-Transform optimize --compress draco) | - | "
       << (n ? percent(peer) + " (median of " + std::to_string(n) + " models)" : std::string("not measurable (failed)")) << " |\n";
  }
  const ModelResult* checkin = nullptr;
  for (const ModelResult& m : report.models)
    if (m.source == "preset:checkin") checkin = &m;
  std::string checkin_cell = "not measurable: the checkin preset was not part of this run";
  if (checkin && !checkin->ok) checkin_cell = "not measurable: " + checkin->error;
  if (checkin && checkin->ok) {
    checkin_cell = "generated check-in island: " + grouped(checkin->components) + " components, " +
                   grouped(checkin->instanced_triangles) + " triangles";
    for (const std::string& p : presets) {
      const ContenderResult* c = findRow(*checkin, p);
      if (!c) continue;
      checkin_cell += "; " + p + ": " +
                      (c->ok ? grouped(c->unique_meshes) + " unique meshes, " + grouped(c->stored_triangles) + " stored triangles, " +
                                   percent(reduction(c->bytes, checkin->raw_bytes)) + " fewer bytes"
                             : "failed (" + c->error + ")");
    }
  }
  md << "| instancing on the check-in island (Fig. 10c) | 1,367 components -> 374; 211,000 -> 50,600 triangles; -76% data | "
     << mdEscape(checkin_cell) << " |\n";
  {
    // Pooled over every model: triangles drawn per component before and after mepack-paper's
    // pipeline, grouped like the paper's Figure 11 (straight segments are "simple").
    struct Pool {
      double components = 0, before = 0, after = 0;
    };
    std::map<std::string, Pool> pools;
    size_t models_used = 0;
    for (const ModelResult& m : report.models) {
      const ContenderResult* c = findRow(m, "mepack-paper");
      if (!m.ok || !c || !c->ok || !c->stats.is_object() || !c->stats.contains("simplification_by_class")) continue;
      ++models_used;
      for (auto& [cls, v] : c->stats["simplification_by_class"].items()) {
        std::string group = cls == "IfcPipeSegment" || cls == "IfcDuctSegment" || cls == "IfcCableCarrierSegment"
                                ? "segments (simple: IfcPipeSegment, IfcDuctSegment, IfcCableCarrierSegment)"
                            : cls == "IfcPipeFitting" || cls == "IfcDuctFitting" || cls == "IfcCableCarrierFitting"
                                ? "fittings (complicated: IfcPipeFitting, IfcDuctFitting)"
                            : cls == "IfcValve" || cls == "IfcFlowController" || cls == "IfcPump" || cls == "IfcFlowMovingDevice" ||
                                      cls == "IfcFlowTerminal" || cls == "IfcAirTerminal" || cls == "IfcSanitaryTerminal"
                                ? "valves, pumps, terminals (complicated)"
                                : "all other classes";
        Pool& p = pools[group];
        p.components += v.value("components", 0.0);
        p.before += v.value("triangles_before", 0.0);
        p.after += v.value("triangles_after", 0.0);
      }
    }
    std::string cell;
    for (const auto& [group, p] : pools)
      cell += (cell.empty() ? "" : "; ") + group + ": " + percent(reduction(p.after, p.before)) + " fewer triangles (" +
              grouped(p.components) + " components, " + grouped(p.before) + " -> " + grouped(p.after) + ")";
    if (cell.empty()) cell = "not measurable: mepack-paper did not run or reported no classes";
    else cell = "mepack-paper, pooled over " + std::to_string(models_used) + " models: " + cell;
    md << "| simplification rate per component (Fig. 11) | 70-80% complicated (camera, elbow, tuyere), 40-50% simple (pipe) | "
       << mdEscape(cell) << " |\n";
  }

  md << "\n## Per model\n\n";
  for (const ModelResult& m : report.models) {
    md << "### " << m.name << "\n\n";
    md << "Source: `" << m.source << "`";
    if (m.ok)
      md << "; " << grouped(m.components) << " components, " << grouped(m.meshes) << " meshes, " << grouped(m.triangles)
         << " stored / " << grouped(m.instanced_triangles) << " drawn triangles, raw GLB " << grouped(m.raw_bytes)
         << " bytes, bounding-box diagonal " << fixed(m.diagonal_m, 2) << " m, import " << fixed(m.import_seconds, 2) << " s; "
         << grouped(m.inside_out_meshes) << " inside-out meshes (negative signed volume, " << percent(m.inside_out_area_share)
         << " of the area).\n\n";
    else
      md << ". **Failed**: " << mdEscape(m.error) << "; every contender is listed as failed below.\n\n";
    if (m.ok) {
      md << "![" << m.name << " bytes vs error](" << image_dir << "/scatter_" << m.name << ".svg)\n";
      md << "![" << m.name << " bytes per contender](" << image_dir << "/bars_" << m.name << ".svg)\n\n";
    }
    writeModelTable(md, m);
    md << "\n";
  }
  md << "## Contenders\n\n";
  if (!report.models.empty())
    for (const ContenderResult& c : report.models.front().contenders)
      md << "- **" << c.name << "**: " << mdEscape(c.description) << (c.command.empty() ? "" : " (`" + mdEscape(c.command) + "`)") << "\n";
  return md.str();
}

namespace {

Status writeText(const fs::path& path, const std::string& text) { return writeFile(path.string(), text.data(), text.size()); }

Status writeCharts(const HarnessReport& report, const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  for (const ModelResult& m : report.models) {
    if (!m.ok) continue;
    MEPACK_RETURN_IF_ERROR(writeText(dir / ("scatter_" + m.name + ".svg"), scatterSvg(m)));
    MEPACK_RETURN_IF_ERROR(writeText(dir / ("bars_" + m.name + ".svg"), barsSvg(m)));
  }
  return {};
}

}  // namespace

Status writeReport(const HarnessReport& report, const std::string& dir) {
  fs::path d(dir);
  std::error_code ec;
  fs::create_directories(d, ec);
  MEPACK_RETURN_IF_ERROR(writeText(d / "results.json", reportToJson(report).dump(1)));
  MEPACK_RETURN_IF_ERROR(writeText(d / "results.csv", reportToCsv(report)));
  std::string md = reportToMarkdown(report, "charts");
  MEPACK_RETURN_IF_ERROR(writeText(d / "report.md", md));
  MEPACK_RETURN_IF_ERROR(writeCharts(report, d / "charts"));
  // One HTML page: the summary and tables as preformatted Markdown beside the inline charts.
  std::ostringstream html;
  html << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>mepack comparison</title>\n"
          "<style>body{font-family:sans-serif;margin:2em;max-width:1400px}pre{white-space:pre-wrap;font-size:12px;"
          "background:#f6f6f6;padding:1em}img{border:1px solid #ccc;margin:4px}</style></head><body>\n";
  html << "<h1>mepack comparison</h1>\n<p>Command: <code>" << xmlEscape(report.command_line) << "</code>. Data: "
       << "<a href=\"results.csv\">results.csv</a>, <a href=\"results.json\">results.json</a>, <a href=\"report.md\">report.md</a>.</p>\n";
  for (const ModelResult& m : report.models) {
    html << "<h2>" << xmlEscape(m.name) << "</h2>\n";
    if (!m.ok) {
      html << "<p style=\"color:#a00\">failed: " << xmlEscape(m.error) << "</p>\n";
      continue;
    }
    html << "<img src=\"charts/scatter_" << xmlEscape(m.name) << ".svg\"><img src=\"charts/bars_" << xmlEscape(m.name) << ".svg\">\n";
  }
  html << "<h2>Tables</h2>\n<pre>" << xmlEscape(md) << "</pre>\n</body></html>\n";
  return writeText(d / "index.html", html.str());
}

// The part of a benchmark page between `<!-- benchmarks-summary -->` and
// `<!-- /benchmarks-summary -->`, so that this page also shows the headline measurements of the
// others (the station's time, memory and growth curve) as their last real run wrote them.
// `file` is relative to the docs folder; the summary's relative links are rebased onto it.
static std::string pageSummary(const fs::path& docs_dir, const std::string& file) {
  std::ifstream in(docs_dir / file);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string begin = "<!-- benchmarks-summary -->", end = "<!-- /benchmarks-summary -->";
  size_t b = text.find(begin), e = text.find(end);
  if (b == std::string::npos || e == std::string::npos || e < b) return "";
  std::string summary = text.substr(b + begin.size(), e - b - begin.size());
  std::string folder = fs::path(file).parent_path().generic_string();
  if (!folder.empty()) {
    for (size_t at = 0; (at = summary.find("](", at)) != std::string::npos; at += 2) {
      size_t target = at + 2;
      if (summary.compare(target, 4, "http") != 0 && summary.compare(target, 1, "#") != 0)
        summary.insert(target, folder + "/");
    }
  }
  return "\n" + summary + "\n";
}

Status writeBenchmarksDoc(const HarnessReport& report, const std::string& docs_dir) {
  fs::path d(docs_dir);
  MEPACK_RETURN_IF_ERROR(writeCharts(report, d / "benchmarks"));
  std::string md = reportToMarkdown(report, "benchmarks");
  // Benchmarks of single stages live beside this page; link the ones that exist.
  std::string see_also;
  for (const auto& [file, what] : std::vector<std::pair<std::string, std::string>>{
           {"benchmarks/station.md", "station scale (10 M triangles): optimize speed and memory"},
           {"codecs.md", "the codecs alone (normal codecs, mesh stream, dictionary)"},
           {"simplification.md", "simplification alone (matched-count comparison, Figure 11 rates)"},
           {"similarity.md", "similarity mapping and instancing alone"},
           {"normals.md", "normal regeneration (method table) and the browser render test"}})
    if (fs::exists(d / file)) see_also += "- [" + file + "](" + file + "): " + what + "\n" + pageSummary(d, file);
  if (!see_also.empty()) {
    size_t at = md.find("\n## Per model\n");
    std::string section = "\n## Other benchmark pages\n\n" + see_also;
    md = at == std::string::npos ? md + section : md.insert(at, section);
  }
  return writeText(d / "benchmarks.md", md);
}

}  // namespace mepack::compare
