#pragma once
// hdr3d-capture's report (docs/tools.md): the device list of --list, and the parameters and
// results of a recording (a LiveRecording and its SessionResult) as JSON.

#include <nlohmann/json.hpp>
#include <ostream>
#include <vector>

#include "hdr3d/capture/openni2/live_recording.h"
#include "hdr3d/capture/openni2/openni2_device.h"
#include "hdr3d/capture/recording_session.h"

namespace hdr3d::tool {

// --list: per device a line "URI  NAME (VENDOR)  serial S  firmware F", its error, per sensor
// its modes (grouped by size and format, with the frame rates) and camera controls, and whether
// hardware registration is available.
void PrintDeviceList(std::ostream& out, const std::vector<capture::openni2::DeviceInfo>& devices);
// results.devices of --list.
nlohmann::json DeviceListJson(const std::vector<capture::openni2::DeviceInfo>& devices);

// Adds the recording's options to the report's "parameters".
void AddRecordingParameters(const capture::openni2::LiveRecording& recording,
                            nlohmann::json* parameters);

// The report's "results" of a recording: stop reason, per camera its counts, streams and
// exposures, the skew between devices, the writer's statistics and every step.
nlohmann::json RecordingResultsJson(const capture::openni2::LiveRecording& recording,
                                    const capture::SessionResult& result);

}  // namespace hdr3d::tool
