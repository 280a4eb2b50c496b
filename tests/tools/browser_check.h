#pragma once

// Opens an HTML page in headless Chromium as a person's browser would, takes a screenshot and
// reports what rendered: images that failed to load, panels that came out empty, and where
// the fit status sits. Chromium is FACETLAB_CHROMIUM or `chromium` on the PATH (scripts/test
// installs Debian's package); without it, available is false and the tests skip.

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "tests/tools/run_cli.h"

namespace facetlab::test {

struct BrowserCheck {
  bool available = false;
  std::string problem;         // why the check could not run
  nlohmann::json page;         // images, broken, empty, status_top, summary_top, title
  std::string screenshot_png;  // path
};

inline std::string chromium_binary() {
  if (const char* given = std::getenv("FACETLAB_CHROMIUM")) {
    return std::filesystem::exists(given) ? given : "";
  }
  FILE* pipe = popen("command -v chromium 2>/dev/null", "r");
  if (pipe == nullptr) return "";
  char path[512] = {0};
  const bool found = fgets(path, sizeof path, pipe) != nullptr;
  pclose(pipe);
  std::string binary = found ? path : "";
  while (!binary.empty() && (binary.back() == '\n' || binary.back() == '\r')) binary.pop_back();
  return binary;
}

// The checker page: loads the report in a same-size iframe and writes its findings as JSON
// into <pre id="result"> (file access between the two pages needs
// --allow-file-access-from-files).
inline std::string checker_html(const std::string& report_file_name) {
  return R"(<!DOCTYPE html><html><body style="margin:0"><pre id="result">pending</pre>
<iframe id="page" src=")" +
         report_file_name + R"(" style="width:1280px;height:1600px;border:0"></iframe>
<script>
function loads(src) {
  return new Promise(done => { const i = new Image();
    i.onload = () => done(i.naturalWidth > 0 && i.naturalHeight > 0);
    i.onerror = () => done(false); i.src = src; });
}
function name(e) { return e.tagName.toLowerCase() + (e.id ? '#' + e.id : '') +
                          (e.getAttribute('class') ? '.' + e.getAttribute('class') : ''); }
document.getElementById('page').onload = async () => {
  const doc = document.getElementById('page').contentDocument;
  const out = {images: 0, broken: [], empty: [], panels: 0, status_top: null,
               status_text: '', summary_top: null, title: doc.title};
  const sources = [...doc.querySelectorAll('img')].map(e => e.src)
      .concat([...doc.querySelectorAll('image')].map(e => e.getAttribute('href')));
  for (const s of sources) { out.images++; if (!(await loads(s))) out.broken.push(s.slice(0, 80)); }
  for (const u of doc.querySelectorAll('use')) {
    const target = (u.getAttribute('href') || '').slice(1);
    if (!doc.getElementById(target)) out.broken.push('use #' + target);
  }
  for (const e of doc.querySelectorAll('section, figure, table')) {
    out.panels++;
    const r = e.getBoundingClientRect();
    const heading = e.querySelector('h2');
    const text = e.textContent.replace(heading ? heading.textContent : '', '').trim();
    const drawn = e.querySelector('svg, img, table, li, tr');
    if (r.width < 20 || r.height < 20 || (text === '' && !drawn)) out.empty.push(name(e));
  }
  for (const svg of doc.querySelectorAll('svg')) {
    const r = svg.getBoundingClientRect();
    if (r.width < 50 || r.height < 50 || svg.childElementCount < 2) out.empty.push(name(svg));
  }
  const status = doc.getElementById('status');
  if (status) { out.status_top = status.getBoundingClientRect().top;
                out.status_text = status.textContent.trim();
                if (status.getBoundingClientRect().height < 5) out.empty.push(name(status)); }
  const summary = doc.getElementById('summary');
  if (summary) out.summary_top = summary.getBoundingClientRect().top;
  document.getElementById('result').textContent = JSON.stringify(out);
};
</script></body></html>)";
}

inline std::string read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

// Runs the checks on `report_html` (a file); `scratch` is a folder the check may write to.
inline BrowserCheck check_in_browser(const std::string& report_html, const std::string& scratch) {
  BrowserCheck check;
  const std::string chromium = chromium_binary();
  if (chromium.empty()) {
    check.problem =
        "chromium not found (neither FACETLAB_CHROMIUM nor `chromium` on the PATH; "
        "scripts/install-browser installs Debian's package): the report is not checked in a "
        "browser";
    return check;
  }
  namespace fs = std::filesystem;
  const fs::path report = fs::absolute(report_html);
  const fs::path checker = report.parent_path() / "browser_check.html";
  std::ofstream(checker) << checker_html(report.filename().string());
  const std::string common = "timeout 120 " + chromium +
                             " --headless --no-sandbox --disable-gpu --hide-scrollbars "
                             "--user-data-dir=" +
                             (fs::path(scratch) / "chromium-profile").string();
  const std::string dom_file = (fs::path(scratch) / "dom.html").string();
  const int dom = std::system((common +
                               " --allow-file-access-from-files --virtual-time-budget=10000 "
                               "--dump-dom file://" +
                               checker.string() + " >" + dom_file + " 2>/dev/null")
                                  .c_str());
  check.screenshot_png = (fs::path(scratch) / "screenshot.png").string();
  const int shot =
      std::system((common + " --window-size=1280,1600 --screenshot=" + check.screenshot_png +
                   " file://" + report.string() + " >/dev/null 2>&1")
                      .c_str());
  check.available = true;
  if (dom != 0 || shot != 0) {
    check.problem =
        "chromium failed (exit " + std::to_string(dom) + ", " + std::to_string(shot) + ")";
    return check;
  }
  const std::string text = read_all(dom_file);
  const std::string open = "<pre id=\"result\">";
  const size_t start = text.find(open);
  const size_t end = text.find("</pre>", start);
  if (start == std::string::npos || end == std::string::npos) {
    check.problem = "no result in the checker page";
    return check;
  }
  std::string json = text.substr(start + open.size(), end - start - open.size());
  // --dump-dom escapes the text: &quot; does not occur in JSON.stringify's output, & < > do.
  for (const auto& [entity, plain] :
       {std::pair<std::string, std::string>{"&lt;", "<"}, {"&gt;", ">"}, {"&amp;", "&"}}) {
    for (size_t at = json.find(entity); at != std::string::npos; at = json.find(entity, at)) {
      json.replace(at, entity.size(), plain);
      at += plain.size();
    }
  }
  check.page = nlohmann::json::parse(json, nullptr, false);
  if (check.page.is_discarded()) check.problem = "checker result is not JSON: " + json;
  return check;
}

}  // namespace facetlab::test
