#pragma once
// Camera poses given relative to a route (SPEC §4 frames: yaw from the
// direction of increasing index, pitch below the horizontal, roll about the
// optical axis; height above the floor at the nadir), and the text forms
// used on the command line.
#include <map>
#include <string>

#include "common/camera.h"
#include "gen/layout.h"
#include "render/floor_shape.h"

namespace guidepath::render {

struct TrackPose {
  std::string route;
  double s_mm = 0, lateral_mm = 0, height_mm = 0;
  double yaw_deg = 0, pitch_deg = 90, roll_deg = 0;
};

// Index of the route with this id; throws InputError naming `where`.
int route_index(const gen::Layout& layout, const std::string& id, const std::string& where);

CameraPose camera_pose_from_track(const gen::Layout& layout, const FloorShape& floor, const TrackPose& pose, const std::string& where);

// "key=value,key=value": numbers, plus `route` as text. Unknown keys and
// unreadable numbers are InputErrors naming `where`.
std::map<std::string, std::string> parse_key_values(const std::string& text, const std::string& where,
                                                    const std::vector<std::string>& allowed);
double kv_number(const std::map<std::string, std::string>& kv, const std::string& key, double fallback, const std::string& where);

// --pose: plant form "x=..,y=..,z=..,heading=..,pitch=..,roll=.." or track
// form "route=main,s=..,lateral=..,height=..,yaw=..,pitch=..,roll=..".
// Height, pitch and roll default to the camera's mount. Throws InputError for
// a pose under the floor.
CameraPose parse_pose(const std::string& text, const gen::Layout& layout, const Camera& camera, const FloorShape& floor,
                      const std::string& where);

// --ramp "route=main,s=2000,grade=5" (percent) or "x=..,y=..,heading=..,grade=..";
// --bump "route=main,s=1000,lateral=0,height=20,radius=150" or "x=..,y=..,height=..,radius=..".
Ramp parse_ramp(const std::string& text, const gen::Layout& layout, const std::string& where);
Bump parse_bump(const std::string& text, const gen::Layout& layout, const std::string& where);

}  // namespace guidepath::render
