// floatgs: with no GPU (a software WebGL renderer: SwiftShader, llvmpipe, ...), draw the 3-D view at half
// the window's resolution. Every frame is rasterised on the CPU, at a cost that grows with the pixels
// drawn; at half resolution a 2-core machine keeps the drone's pose and the plots live. It runs before
// viser's page script, which reads `fixedDpr` from the address once. An address that already says
// `fixedDpr` (e.g. `?fixedDpr=1` for full resolution) is left as it is.
(function () {
  var params = new URLSearchParams(window.location.search);
  if (params.has("fixedDpr")) return;
  var gl = null;
  try {
    gl = document.createElement("canvas").getContext("webgl");
  } catch (e) {
    return;
  }
  var info = gl && gl.getExtension("WEBGL_debug_renderer_info");
  var renderer = info ? String(gl.getParameter(info.UNMASKED_RENDERER_WEBGL)).toLowerCase() : "";
  var lose = gl && gl.getExtension("WEBGL_lose_context");
  if (lose) lose.loseContext();
  if (!/swiftshader|llvmpipe|softpipe|software/.test(renderer)) return;
  params.set("fixedDpr", "0.5");
  window.history.replaceState(null, "", window.location.pathname + "?" + params.toString() + window.location.hash);
})();
