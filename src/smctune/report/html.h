#pragma once
// report.html: the report as one self-contained HTML file, rendered from report.md (the one
// source of the report's content) by a converter for the markdown subset smctune writes:
// headings, paragraphs, bullet lists, pipe tables, **bold**, *italics*, `code`, links and
// images. An image figures/NAME.png is embedded as figures/NAME.svg (vector: it zooms) or, if
// there is no SVG, as the PNG, both as data: URIs, so the file needs nothing beside it. A
// navigation bar lists the sections; "gains to copy" holds each tuned set's command-line keys.
// A small script checks the page when it loads (every figure decoded, tables present) and
// writes the outcome into <body data-selfcheck="...">, which the headless-browser test reads.

#include <string>
#include <vector>

namespace smctune {

struct HtmlCopyBlock {
  std::string title;  // e.g. "tuned_intsmc: smctune simulate --gains ..."
  std::string text;   // the lines to copy
};

// `markdown`: report.md; `dir`: the folder its image paths are relative to.
std::string ReportHtml(const std::string& markdown, const std::string& dir,
                       const std::vector<HtmlCopyBlock>& copy_blocks);

// Escapes & < > " for HTML text and attributes.
std::string HtmlEscaped(const std::string& text);
std::string Base64(const std::string& bytes);

}  // namespace smctune
