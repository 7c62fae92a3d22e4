#include "smctune/report/html.h"

#include <algorithm>
#include <cctype>
#include <fstream>
#include <iterator>
#include <sstream>

namespace smctune {
namespace {

std::string ReadBytes(const std::string& path, bool* ok) {
  std::ifstream in(path, std::ios::binary);
  *ok = static_cast<bool>(in);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// An image of the report as a data: URI (the SVG beside a PNG if there is one).
std::string ImageSource(const std::string& dir, const std::string& path) {
  bool ok = false;
  const std::string stem = path.size() > 4 && path.compare(path.size() - 4, 4, ".png") == 0
                               ? path.substr(0, path.size() - 4)
                               : path;
  std::string bytes = ReadBytes(dir + "/" + stem + ".svg", &ok);
  if (ok) return "data:image/svg+xml;base64," + Base64(bytes);
  bytes = ReadBytes(dir + "/" + path, &ok);
  if (ok) return "data:image/png;base64," + Base64(bytes);
  return HtmlEscaped(path);  // missing: the self-check reports it
}

// "Summary" -> "summary", "Nominal tracking case (...)" -> "nominal-tracking-case"
std::string Anchor(const std::string& heading) {
  std::string id;
  for (char c : heading) {
    if (std::isalnum(static_cast<unsigned char>(c))) {
      id += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    } else if (!id.empty() && id.back() != '-') {
      id += '-';
    }
    if (c == '(' || id.size() > 60) break;
  }
  while (!id.empty() && id.back() == '-') id.pop_back();
  return id;
}

// Inline markup of one line: escapes, then `code`, **bold**, *italics*, ![alt](src), [text](href).
std::string Inline(const std::string& text, const std::string& dir) {
  std::string out;
  for (std::size_t i = 0; i < text.size();) {
    const char c = text[i];
    if (c == '\\' && i + 1 < text.size() && (text[i + 1] == '|' || text[i + 1] == '*')) {
      out += text[i + 1];
      i += 2;
    } else if (c == '`') {
      const std::size_t end = text.find('`', i + 1);
      if (end == std::string::npos) {
        out += HtmlEscaped("`");
        ++i;
        continue;
      }
      out += "<code>" + HtmlEscaped(text.substr(i + 1, end - i - 1)) + "</code>";
      i = end + 1;
    } else if (text.compare(i, 2, "**") == 0) {
      const std::size_t end = text.find("**", i + 2);
      if (end == std::string::npos) {
        out += "**";
        i += 2;
        continue;
      }
      out += "<strong>" + Inline(text.substr(i + 2, end - i - 2), dir) + "</strong>";
      i = end + 2;
    } else if (c == '*' && i + 1 < text.size() && text[i + 1] != ' ' &&
               text.find('*', i + 1) != std::string::npos) {
      const std::size_t end = text.find('*', i + 1);
      out += "<em>" + Inline(text.substr(i + 1, end - i - 1), dir) + "</em>";
      i = end + 1;
    } else if ((c == '!' && text.compare(i, 2, "![") == 0) || c == '[') {
      const bool image = c == '!';
      const std::size_t open = i + (image ? 2 : 1);
      const std::size_t close = text.find("](", open);
      const std::size_t end = close == std::string::npos ? close : text.find(')', close + 2);
      if (end == std::string::npos) {
        out += HtmlEscaped(std::string(1, c));
        ++i;
        continue;
      }
      const std::string label = text.substr(open, close - open);
      const std::string target = text.substr(close + 2, end - close - 2);
      if (image) {
        out += "<img class=\"figure\" alt=\"" + HtmlEscaped(label) + "\" src=\"" +
               ImageSource(dir, target) + "\">";
      } else {
        out += "<a href=\"" + HtmlEscaped(target) + "\">" + Inline(label, dir) + "</a>";
      }
      i = end + 1;
    } else {
      out += HtmlEscaped(std::string(1, c));
      ++i;
    }
  }
  return out;
}

// The cells of a pipe-table row ("| a | b \| c |" -> {"a", "b \| c"}).
std::vector<std::string> Cells(const std::string& row) {
  std::vector<std::string> cells;
  std::string cell;
  for (std::size_t i = 1; i < row.size(); ++i) {
    if (row[i] == '\\' && i + 1 < row.size() && row[i + 1] == '|') {
      cell += "\\|";
      ++i;
    } else if (row[i] == '|') {
      const std::size_t a = cell.find_first_not_of(' ');
      const std::size_t b = cell.find_last_not_of(' ');
      cells.push_back(a == std::string::npos ? "" : cell.substr(a, b - a + 1));
      cell.clear();
    } else {
      cell += row[i];
    }
  }
  return cells;
}

constexpr const char* kStyle = R"(
body{font-family:system-ui,sans-serif;margin:0;color:#1d1d1f;line-height:1.45}
nav{position:fixed;top:0;left:0;bottom:0;width:15rem;overflow-y:auto;background:#f4f5f7;
    border-right:1px solid #ddd;padding:1rem;font-size:.9rem}
nav a{display:block;color:#1f4e8c;text-decoration:none;padding:.15rem 0}
main{margin-left:17rem;padding:1rem 2rem 4rem;max-width:80rem}
table{border-collapse:collapse;margin:.8rem 0;font-size:.85rem;display:block;max-width:100%;
      overflow-x:auto}
th,td{border:1px solid #ccc;padding:.25rem .5rem;text-align:left;vertical-align:top}
th{background:#eef1f5}
img.figure{max-width:100%;height:auto;border:1px solid #eee}
code,pre{font-family:ui-monospace,monospace;font-size:.85rem;background:#f4f5f7}
pre{padding:.6rem;overflow-x:auto;white-space:pre-wrap}
button.copy{float:right;font-size:.8rem}
)";

// Runs on load: every figure decoded, at least one table, the results card (the first table
// after the "Results" heading) inside the first screen, and no element wider than the window;
// the outcome in data-selfcheck, with the smallest figure text as rendered (px).
constexpr const char* kSelfCheck = R"(
window.addEventListener('load', function () {
  var images = Array.prototype.slice.call(document.querySelectorAll('img.figure'));
  var broken = images.filter(function (i) { return !(i.complete && i.naturalWidth > 0); });
  var tables = document.querySelectorAll('table').length;
  var heading = document.querySelector('main h2');
  var card = heading && heading.textContent === 'Results' ? heading.nextElementSibling : null;
  var onScreen = card && card.tagName === 'TABLE' &&
      card.getBoundingClientRect().bottom <= window.innerHeight ? 1 : 0;
  var width = document.documentElement.clientWidth;
  // The page's blocks (a wide table scrolls inside its own box) and the page itself.
  var wide = Array.prototype.filter.call(document.querySelectorAll('main > *'), function (e) {
    return e.getBoundingClientRect().right > width + 1;
  }).length + (document.documentElement.scrollWidth > width ? 1 : 0);
  // The smallest text of the figures as the page shows it: each embedded SVG's smallest font
  // size times the scale it is rendered at (its width on the page / its own width).
  var textPx = images.reduce(function (m, i) {
    var src = i.getAttribute('src');
    var prefix = 'data:image/svg+xml;base64,';
    if (i.naturalWidth === 0 || src.indexOf(prefix) !== 0) return m;
    var sizes = atob(src.substring(prefix.length)).match(/font-size="[0-9.]+"/g) || [];
    var scale = i.getBoundingClientRect().width / i.naturalWidth;
    return sizes.reduce(function (n, s) {
      return Math.min(n, parseFloat(s.substring(11)) * scale);
    }, m);
  }, Infinity);
  var ok = broken.length === 0 && tables > 0 && onScreen === 1 && wide === 0;
  document.body.setAttribute('data-selfcheck', (ok ? 'ok' : 'failed') +
      ' figures=' + images.length + ' broken=' + broken.length + ' tables=' + tables +
      ' card=' + onScreen + ' overflowing=' + wide + ' width=' + width +
      ' figure_text_px=' + (isFinite(textPx) ? textPx.toFixed(1) : 'none'));
  document.querySelectorAll('button.copy').forEach(function (b) {
    b.addEventListener('click', function () {
      var text = document.getElementById(b.getAttribute('data-target')).textContent;
      if (navigator.clipboard) navigator.clipboard.writeText(text).catch(function () {});
    });
  });
});
)";

}  // namespace

std::string HtmlEscaped(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string Base64(const std::string& bytes) {
  static const char* kDigits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::size_t n = std::min<std::size_t>(3, bytes.size() - i);
    unsigned v = 0;
    for (std::size_t k = 0; k < 3; ++k) {
      v = (v << 8) | (k < n ? static_cast<unsigned char>(bytes[i + k]) : 0u);
    }
    for (std::size_t k = 0; k < 4; ++k) {
      out += k <= n ? kDigits[(v >> (18 - 6 * k)) & 63] : '=';
    }
  }
  return out;
}

std::string ReportHtml(const std::string& markdown, const std::string& dir,
                       const std::vector<HtmlCopyBlock>& copy_blocks) {
  std::istringstream in(markdown);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  std::ostringstream body, nav;
  std::string title = "smctune report";
  // The open list, if any: "ul" for "- " items, "ol" for "1. " items.
  std::string list;
  bool in_paragraph = false;
  const auto close_list = [&] {
    if (!list.empty()) body << "</" << list << ">\n";
    list.clear();
  };
  const auto close_blocks = [&] {
    close_list();
    if (in_paragraph) body << "</p>\n";
    in_paragraph = false;
  };
  // The text of a list item, and its kind ("" for a line that is none).
  const auto item = [](const std::string& line, std::string* text) -> std::string {
    if (line.rfind("- ", 0) == 0) {
      *text = line.substr(2);
      return "ul";
    }
    const std::size_t digits = line.find_first_not_of("0123456789");
    if (digits > 0 && digits != std::string::npos && line.compare(digits, 2, ". ") == 0) {
      *text = line.substr(digits + 2);
      return "ol";
    }
    return "";
  };
  for (std::size_t k = 0; k < lines.size(); ++k) {
    const std::string& line = lines[k];
    if (line.empty()) {
      close_blocks();
    } else if (line[0] == '#') {
      close_blocks();
      const std::size_t level = line.find_first_not_of('#');
      const std::string text = line.substr(level + 1);
      if (level == 1) title = text;
      const std::string id = Anchor(text) + "-" + std::to_string(k);
      body << "<h" << level << " id=\"" << id << "\">" << Inline(text, dir) << "</h" << level
           << ">\n";
      if (level == 2) nav << "<a href=\"#" << id << "\">" << HtmlEscaped(text) << "</a>\n";
    } else if (std::string text; !item(line, &text).empty()) {
      if (in_paragraph) body << "</p>\n";
      in_paragraph = false;
      const std::string kind = item(line, &text);
      if (kind != list) {
        close_list();
        body << "<" << kind << (kind == "ol" ? " class=\"findings\"" : "") << ">\n";
        list = kind;
      }
      body << "<li>" << Inline(text, dir) << "</li>\n";
    } else if (line[0] == '|' && k + 1 < lines.size() && lines[k + 1].rfind("|---", 0) == 0) {
      close_blocks();
      body << "<table>\n<thead><tr>";
      for (const auto& cell : Cells(line)) body << "<th>" << Inline(cell, dir) << "</th>";
      body << "</tr></thead>\n<tbody>\n";
      for (k += 2; k < lines.size() && !lines[k].empty() && lines[k][0] == '|'; ++k) {
        body << "<tr>";
        for (const auto& cell : Cells(lines[k])) body << "<td>" << Inline(cell, dir) << "</td>";
        body << "</tr>\n";
      }
      --k;
      body << "</tbody></table>\n";
    } else {
      close_list();
      body << (in_paragraph ? "\n" : "<p>") << Inline(line, dir);
      in_paragraph = true;
    }
  }
  close_blocks();
  std::ostringstream html;
  html << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
       << "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n<title>"
       << HtmlEscaped(title) << "</title>\n<style>" << kStyle << "</style>\n</head>\n<body>\n"
       << "<nav>\n<strong>" << HtmlEscaped(title) << "</strong>\n";
  if (!copy_blocks.empty()) nav << "<a href=\"#gains-to-copy\">Gains to copy</a>\n";
  html << nav.str() << "</nav>\n<main>\n" << body.str();
  if (!copy_blocks.empty()) {
    html << "<h2 id=\"gains-to-copy\">Gains to copy</h2>\n";
    for (std::size_t b = 0; b < copy_blocks.size(); ++b) {
      const std::string id = "copy-" + std::to_string(b);
      html << "<p><strong>" << HtmlEscaped(copy_blocks[b].title)
           << "</strong> <button class=\"copy\" data-target=\"" << id << "\">copy</button></p>\n"
           << "<pre id=\"" << id << "\">" << HtmlEscaped(copy_blocks[b].text) << "</pre>\n";
    }
  }
  html << "</main>\n<script>" << kSelfCheck << "</script>\n</body>\n</html>\n";
  return html.str();
}

}  // namespace smctune
