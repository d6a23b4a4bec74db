#pragma once
// YAML files through OpenCV's FileStorage, so cv2.FileStorage and cv::FileStorage read them.
// Formats (fields, units, frames, versions) are documented in docs/formats.md.
//
// Every Read* validates fully and throws InputError naming the file and the field on any
// problem; every Write* validates its input, then writes atomically (temporary file + rename).
// Parse*/Format* are the in-memory forms (the file readers call them; fuzzers and tests too).

#include <string>

#include "hdr3d/camera/rig.h"
#include "hdr3d/depth/depth_model.h"
#include "hdr3d/photometric/response.h"

namespace hdr3d {

inline constexpr int kYamlFormatVersion = 1;

Rig ReadRigYaml(const std::string& path);
Rig ParseRigYaml(const std::string& text, const std::string& source);
void WriteRigYaml(const std::string& path, const Rig& rig);
std::string FormatRigYaml(const Rig& rig);

Response ReadResponseYaml(const std::string& path);
// What a tool's --response names: a built-in response ("srgb", "rec709": RGB through the
// standard curve, Response::Srgb / Rec709; "linear": Response::Linear), 8-bit unless the images
// say otherwise, or else a response YAML file (ReadResponseYaml; write ./srgb for a file of
// that name).
bool IsResponsePreset(const std::string& name);
Response ReadResponse(const std::string& file_or_preset);
// A built-in response for images of `bits` (8 or 16) and `channels` (1 or 3); the file otherwise.
Response ReadResponse(const std::string& file_or_preset, int bits, int channels);
Response ParseResponseYaml(const std::string& text, const std::string& source);
void WriteResponseYaml(const std::string& path, const Response& response);
std::string FormatResponseYaml(const Response& response);

DepthModel ReadDepthModelYaml(const std::string& path);
DepthModel ParseDepthModelYaml(const std::string& text, const std::string& source);
void WriteDepthModelYaml(const std::string& path, const DepthModel& model);
std::string FormatDepthModelYaml(const DepthModel& model);

VirtualCamera ReadVirtualCameraYaml(const std::string& path);
VirtualCamera ParseVirtualCameraYaml(const std::string& text, const std::string& source);
void WriteVirtualCameraYaml(const std::string& path, const VirtualCamera& camera);
std::string FormatVirtualCameraYaml(const VirtualCamera& camera);

// The value of the top-level `format` key of a hdr3d YAML text ("hdr3d-rig", ...), or "" when
// the text is not a hdr3d YAML file. Never throws.
std::string SniffYamlFormat(const std::string& text);
// Throws InputError naming `source` and the line when `text` is not of the shape every hdr3d
// YAML reader requires before OpenCV sees it (docs/robustness.md): the reason SniffYamlFormat
// found no format, for a file that has one.
void CheckYamlText(const std::string& text, const std::string& source);

}  // namespace hdr3d
