#version 450 core
// The coverage pass: every sample a part covers gets 1. Rendered multisampled and resolved, a
// pixel's value is the fraction of it that parts cover (render/renderer.h, RenderRequest::coverage).
layout(location = 0) out float out_covered;

void main() { out_covered = 1.0; }
