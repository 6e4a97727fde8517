// Text files compiled into swarmcap by cmake/EmbedText.cmake at build time:
// the viewer page's template and script (viewer/ in the repository, always)
// and three.js (viewer/node_modules/three from the npm registry, only in a
// build with -DSWARMCAP_WITH_VIEWER=ON, which then defines
// SWARMCAP_WITH_VIEWER for its users; the three symbols exist only there).
#pragma once

#include <string_view>

namespace swarmcap::view::embedded {

extern const std::string_view kPageHtml;  // viewer/page.html
extern const std::string_view kAppJs;     // viewer/app.js

#ifdef SWARMCAP_WITH_VIEWER
extern const std::string_view kThreeCoreJs;       // three/build/three.core.js
extern const std::string_view kThreeModuleJs;     // three/build/three.module.js
extern const std::string_view kOrbitControlsJs;   // three/examples/jsm/controls/OrbitControls.js
extern const std::string_view kThreeVersion;      // three/package.json's version
#endif

}  // namespace swarmcap::view::embedded
