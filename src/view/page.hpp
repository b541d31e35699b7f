// The guidance page (page.html), embedded in exc-view at build time (embed_page.cmake): one
// self-contained HTML document with its script and style inline, nothing fetched but /events.
#pragma once

namespace exc::view {

extern const char* const kPageHtml;

}  // namespace exc::view
