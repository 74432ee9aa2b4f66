/* One layer of the GL blend engine: the layer's premultiplied pixel, which fixed-function
   blending (ONE_MINUS_DST_ALPHA, ONE) puts under what is already there. */
layout(binding = 0) uniform sampler2D layer;
layout(location = 0) out vec4 colour;

void main() { colour = texelFetch(layer, ivec2(gl_FragCoord.xy), 0); }
