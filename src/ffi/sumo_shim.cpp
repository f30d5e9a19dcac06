// sumo_shim.cpp: implementation of sumo_shim.h over Debian's libsumo (C++17).
//
// Rule of this file: every entry point runs its body inside GUARD, which
// turns any C++ exception into a status code plus a kept message. Nothing
// unwinds into Rust.

#include "sumo_shim.h"

// Debian's libsumocpp is built with the GUI; its header declares the GUI
// functions (libsumo::GUI::screenshot, trackVehicle, ...) only under this.
#define HAVE_LIBSUMOGUI 1
#include <libsumo/libsumo.h>

#include <exception>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <vector>

namespace {

struct Lane {
    std::string id;
    int32_t edge = -1;
    int32_t index_in_edge = 0;
    double width = 0, length = 0, max_speed = 0;
    bool internal = false;
    // its end is an urban junction: a traffic light, or crossing traffic's priority rules
    bool urban = false;
    std::vector<double> shape;  // x0, y0, x1, y1, ...
    std::vector<int32_t> successors;
};

struct Vehicle {
    std::string id;
    bool cached = false;
    int32_t vclass = -1, vtype = -1;
    double length = 0, width = 0;
};

struct State {
    std::string last_error;
    std::vector<Lane> lanes;
    std::unordered_map<std::string, int32_t> lane_index;
    std::vector<std::string> edges;
    std::vector<Vehicle> vehicles;  // indexed by handle
    std::unordered_map<std::string, int32_t> vehicle_index;
    std::vector<std::string> vclasses, vtypes;
    std::unordered_map<std::string, int32_t> vclass_index, vtype_index;
    std::vector<std::string> control_errors;
    std::unordered_set<std::string> routes, types;  // added by sg_add_vehicle
    // In sumo-gui, libsumo's loaded / departed lists stay empty (its vehicle
    // listener is set up by Simulation::load, which the GUI does not call):
    // they are found by difference from the ids seen so far.
    bool gui = false;
    std::unordered_set<std::string> seen_loaded, seen_departed;

    void reset() {
        gui = false;
        seen_loaded.clear();
        seen_departed.clear();
        routes.clear();
        types.clear();
        lanes.clear();
        lane_index.clear();
        edges.clear();
        vehicles.clear();
        vehicle_index.clear();
        vclasses.clear();
        vtypes.clear();
        vclass_index.clear();
        vtype_index.clear();
        control_errors.clear();
    }
};

State g;

int32_t intern(std::vector<std::string>& names, std::unordered_map<std::string, int32_t>& index,
               const std::string& name) {
    auto it = index.find(name);
    if (it != index.end()) return it->second;
    const int32_t i = static_cast<int32_t>(names.size());
    names.push_back(name);
    index.emplace(name, i);
    return i;
}

int32_t vehicle_handle(const std::string& id) {
    auto it = g.vehicle_index.find(id);
    if (it != g.vehicle_index.end()) return it->second;
    const int32_t h = static_cast<int32_t>(g.vehicles.size());
    Vehicle v;
    v.id = id;
    g.vehicles.push_back(v);
    g.vehicle_index.emplace(id, h);
    return h;
}

sg_status fail(sg_status s, const std::string& msg) {
    g.last_error = msg;
    return s;
}

// Newline-joined ids, kept until the next call that returns a list.
void joined(const std::vector<std::string>& ids, std::string& out) {
    out.clear();
    for (const std::string& id : ids) {
        if (!out.empty()) out.push_back('\n');
        out += id;
    }
}

bool valid_handle(int32_t h) { return h >= 0 && static_cast<size_t>(h) < g.vehicles.size(); }
bool valid_lane(int32_t l) { return l >= 0 && static_cast<size_t>(l) < g.lanes.size(); }

void build_lane_table() {
    std::unordered_map<std::string, int32_t> edge_index;
    for (const std::string& lane_id : libsumo::Lane::getIDList()) {
        Lane lane;
        lane.id = lane_id;
        const std::string edge = libsumo::Lane::getEdgeID(lane_id);
        lane.edge = intern(g.edges, edge_index, edge);
        lane.internal = !edge.empty() && edge[0] == ':';
        // SUMO lane ids are "<edge>_<index>"; the index is the lane's place in its edge.
        const size_t us = lane_id.rfind('_');
        lane.index_in_edge = us == std::string::npos ? 0 : std::stoi(lane_id.substr(us + 1));
        lane.width = libsumo::Lane::getWidth(lane_id);
        lane.length = libsumo::Lane::getLength(lane_id);
        lane.max_speed = libsumo::Lane::getMaxSpeed(lane_id);
        for (const libsumo::TraCIPosition& p : libsumo::Lane::getShape(lane_id).value) {
            lane.shape.push_back(p.x);
            lane.shape.push_back(p.y);
        }
        g.lane_index.emplace(lane_id, static_cast<int32_t>(g.lanes.size()));
        g.lanes.push_back(std::move(lane));
    }
    std::unordered_set<std::string> signalised;
    for (const std::string& tls : libsumo::TrafficLight::getIDList()) {
        for (const std::string& l : libsumo::TrafficLight::getControlledLanes(tls)) signalised.insert(l);
    }
    for (Lane& lane : g.lanes) {
        lane.urban = signalised.count(lane.id) > 0;
        for (const libsumo::TraCIConnection& c : libsumo::Lane::getLinks(lane.id)) {
            // right before left, all-way stop, stop sign: crossing traffic decides (a highway
            // merge or diverge is a major / minor / zipper link)
            if (!c.state.empty() && (c.state[0] == '=' || c.state[0] == 's' || c.state[0] == 'w')) lane.urban = true;
            const std::string& next = c.approachedInternal.empty() ? c.approachedLane : c.approachedInternal;
            auto it = g.lane_index.find(next);
            if (it != g.lane_index.end()) lane.successors.push_back(it->second);
        }
    }
}

}  // namespace

#define GUARD(body)                                                 \
    try {                                                           \
        body                                                        \
    } catch (const libsumo::FatalTraCIError& e) {                   \
        return fail(SG_FATAL_ERROR, e.what());                      \
    } catch (const libsumo::TraCIException& e) {                    \
        return fail(SG_TRACI_ERROR, e.what());                      \
    } catch (const std::exception& e) {                             \
        return fail(SG_OTHER_ERROR, e.what());                      \
    } catch (...) {                                                 \
        return fail(SG_OTHER_ERROR, "unknown C++ exception");       \
    }                                                               \
    return SG_OK;

extern "C" {

const char* sg_last_error(void) { return g.last_error.c_str(); }

sg_status sg_load(const char* const* args, int32_t n_args) {
    GUARD({
        g.reset();
        std::vector<std::string> a;
        for (int32_t i = 0; i < n_args; ++i) a.emplace_back(args[i]);
        libsumo::Simulation::load(a);
        if (!libsumo::Simulation::isLoaded()) {
            return fail(SG_OTHER_ERROR, "SUMO did not load a simulation (see SUMO's messages above)");
        }
        build_lane_table();
    })
}

sg_status sg_start_gui(const char* gui_binary, const char* const* args, int32_t n_args) {
    GUARD({
        g.reset();
        // libsumo opens sumo-gui in process when the command's program is sumo-gui
        std::vector<std::string> cmd{gui_binary};
        for (int32_t i = 0; i < n_args; ++i) cmd.emplace_back(args[i]);
        // libsumo's GUI::start copies the command into new char*[argc], and
        // FOX's FXApp::init then writes a NULL terminator at argv[argc], one
        // pointer past the end. With an even argc glibc's 16-byte chunks leave
        // those 8 bytes as slack; with an odd one they overwrite the next
        // chunk's header (seen here as "corrupted size vs. prev_size" and
        // "free(): invalid pointer"). So the GUI's own --start switch (run
        // at once) is given as one token or two, whichever makes argc even.
        if (cmd.size() % 2 == 1) {
            cmd.emplace_back("--start");
        } else {
            cmd.emplace_back("--start");
            cmd.emplace_back("true");
        }
        libsumo::Simulation::start(cmd);
        if (!libsumo::Simulation::isLoaded()) {
            return fail(SG_OTHER_ERROR, "sumo-gui did not load a simulation (see SUMO's messages above)");
        }
        g.gui = true;
        build_lane_table();
    })
}

sg_status sg_set_color(int32_t handle, uint8_t r, uint8_t g_, uint8_t b, uint8_t a) {
    if (!valid_handle(handle)) return fail(SG_BAD_ARGUMENT, "unknown vehicle handle " + std::to_string(handle));
    GUARD({ libsumo::Vehicle::setColor(g.vehicles[handle].id, libsumo::TraCIColor(r, g_, b, a)); })
}

sg_status sg_gui_track(int32_t handle) {
    if (!valid_handle(handle)) return fail(SG_BAD_ARGUMENT, "unknown vehicle handle " + std::to_string(handle));
    GUARD({ libsumo::GUI::trackVehicle(DEFAULT_VIEW, g.vehicles[handle].id); })
}

sg_status sg_gui_zoom(double zoom) { GUARD({ libsumo::GUI::setZoom(DEFAULT_VIEW, zoom); }) }

sg_status sg_gui_screenshot(const char* file, int32_t width, int32_t height) {
    GUARD({ libsumo::GUI::screenshot(DEFAULT_VIEW, file, width, height); })
}

sg_status sg_close(void) {
    GUARD({
        libsumo::Simulation::close();
        g.reset();
    })
}

int32_t sg_is_loaded(void) {
    try {
        return libsumo::Simulation::isLoaded() ? 1 : 0;
    } catch (...) {
        return 0;
    }
}

sg_status sg_option(const char* name, const char** out) {
    GUARD({
        static std::string value;
        value = libsumo::Simulation::getOption(name);
        *out = value.c_str();
    })
}

sg_status sg_step(void) { GUARD({ libsumo::Simulation::step(); }) }

sg_status sg_time(double* out) { GUARD({ *out = libsumo::Simulation::getTime(); }) }

sg_status sg_delta_t(double* out) { GUARD({ *out = libsumo::Simulation::getDeltaT(); }) }

sg_status sg_end_time(double* out) { GUARD({ *out = libsumo::Simulation::getEndTime(); }) }

sg_status sg_min_expected(int32_t* out) { GUARD({ *out = libsumo::Simulation::getMinExpectedNumber(); }) }

sg_status sg_departures(const char** loaded, const char** departed) {
    GUARD({
        static std::string l;
        static std::string d;
        if (g.gui) {
            // a vehicle that enters and leaves within one step is not seen
            std::vector<std::string> new_loaded;
            std::vector<std::string> new_departed;  // (one per line: GUARD is a macro)
            for (const std::string& id : libsumo::Vehicle::getIDList()) {
                if (g.seen_departed.insert(id).second) new_departed.push_back(id);
                if (g.seen_loaded.insert(id).second) new_loaded.push_back(id);
            }
            for (const std::string& id : libsumo::Simulation::getPendingVehicles()) {
                if (g.seen_loaded.insert(id).second) new_loaded.push_back(id);
            }
            joined(new_loaded, l);
            joined(new_departed, d);
        } else {
            joined(libsumo::Simulation::getLoadedIDList(), l);
            joined(libsumo::Simulation::getDepartedIDList(), d);
        }
        *loaded = l.c_str();
        *departed = d.c_str();
    })
}

sg_status sg_pending(const char** out) {
    GUARD({
        static std::string p;
        joined(libsumo::Simulation::getPendingVehicles(), p);
        *out = p.c_str();
    })
}

sg_status sg_vehicle_known(const char* id, int32_t* out) {
    GUARD({
        try {
            // libsumo finds loaded vehicles too, not only those on the road
            libsumo::Vehicle::getTypeID(id);
            *out = 1;
        } catch (const libsumo::TraCIException&) {
            *out = 0;
        }
    })
}

sg_status sg_vtype_ids(const char** out) {
    GUARD({
        static std::string t;
        joined(libsumo::VehicleType::getIDList(), t);
        *out = t.c_str();
    })
}

sg_status sg_vtype_set(const char* type, const char* param, double value) {
    GUARD({
        const std::string t(type);
        const std::string p(param);
        if (p == "tau") {
            libsumo::VehicleType::setTau(t, value);
        } else if (p == "sigma") {
            libsumo::VehicleType::setImperfection(t, value);
        } else if (p == "speedFactor") {
            libsumo::VehicleType::setSpeedFactor(t, value);
        } else if (p == "speedDev") {
            libsumo::VehicleType::setSpeedDeviation(t, value);
        } else if (p == "accel") {
            libsumo::VehicleType::setAccel(t, value);
        } else if (p == "decel") {
            libsumo::VehicleType::setDecel(t, value);
        } else if (p == "minGap") {
            libsumo::VehicleType::setMinGap(t, value);
        } else {
            return fail(SG_BAD_ARGUMENT, "unknown vType parameter '" + p + "'");
        }
    })
}

sg_status sg_version(const char** out) {
    GUARD({
        static std::string v;
        v = libsumo::Simulation::getVersion().second;
        *out = v.c_str();
    })
}

sg_status sg_read_vehicles(sg_vehicle_state* buf, int32_t cap, int32_t* n_out) {
    GUARD({
        const std::vector<std::string> ids = libsumo::Vehicle::getIDList();
        *n_out = static_cast<int32_t>(ids.size());
        if (static_cast<int32_t>(ids.size()) > cap) {
            return fail(SG_BAD_ARGUMENT, "vehicle buffer too small");
        }
        for (size_t i = 0; i < ids.size(); ++i) {
            const std::string& id = ids[i];
            const int32_t h = vehicle_handle(id);
            Vehicle& v = g.vehicles[h];
            if (!v.cached) {
                // Length, width, class and type do not change while a vehicle drives
                // unless someone calls a setter on them; sumo-gail does not.
                v.length = libsumo::Vehicle::getLength(id);
                v.width = libsumo::Vehicle::getWidth(id);
                v.vclass = intern(g.vclasses, g.vclass_index, libsumo::Vehicle::getVehicleClass(id));
                v.vtype = intern(g.vtypes, g.vtype_index, libsumo::Vehicle::getTypeID(id));
                v.cached = true;
            }
            sg_vehicle_state& s = buf[i];
            s.handle = h;
            const libsumo::TraCIPosition p = libsumo::Vehicle::getPosition(id);
            s.x = p.x;
            s.y = p.y;
            s.angle_deg = libsumo::Vehicle::getAngle(id);
            s.speed = libsumo::Vehicle::getSpeed(id);
            s.accel = libsumo::Vehicle::getAcceleration(id);
            s.length = v.length;
            s.width = v.width;
            s.vclass = v.vclass;
            s.vtype = v.vtype;
            auto lane = g.lane_index.find(libsumo::Vehicle::getLaneID(id));
            s.lane = lane == g.lane_index.end() ? -1 : lane->second;
            s.lane_pos = libsumo::Vehicle::getLanePosition(id);
            s.lateral = libsumo::Vehicle::getLateralLanePosition(id);
            s.signals = libsumo::Vehicle::getSignals(id);
        }
    })
}

sg_status sg_vehicle_id(int32_t handle, const char** out) {
    if (!valid_handle(handle)) return fail(SG_BAD_ARGUMENT, "unknown vehicle handle " + std::to_string(handle));
    *out = g.vehicles[handle].id.c_str();
    return SG_OK;
}

sg_status sg_vehicle_handle(const char* id, int32_t* out) {
    GUARD({
        const std::string s(id);
        // Ask SUMO first so that an id that is not in the network is an error.
        libsumo::Vehicle::getSpeed(s);
        *out = vehicle_handle(s);
    })
}

sg_status sg_vehicle_key(const char* id, int32_t* out) {
    GUARD({ *out = vehicle_handle(std::string(id)); })
}

sg_status sg_take_over(int32_t handle) {
    if (!valid_handle(handle)) return fail(SG_BAD_ARGUMENT, "unknown vehicle handle " + std::to_string(handle));
    GUARD({
        const std::string& id = g.vehicles[handle].id;
        libsumo::Vehicle::setSpeedMode(id, 0);
        libsumo::Vehicle::setLaneChangeMode(id, 0);
    })
}

sg_status sg_release(int32_t handle) {
    if (!valid_handle(handle)) return fail(SG_BAD_ARGUMENT, "unknown vehicle handle " + std::to_string(handle));
    GUARD({
        const std::string& id = g.vehicles[handle].id;
        libsumo::Vehicle::setSpeed(id, -1);
        libsumo::Vehicle::setSpeedMode(id, 31);
        libsumo::Vehicle::setLaneChangeMode(id, 1621);
    })
}

sg_status sg_remove(int32_t handle) {
    if (!valid_handle(handle)) return fail(SG_BAD_ARGUMENT, "unknown vehicle handle " + std::to_string(handle));
    GUARD({ libsumo::Vehicle::remove(g.vehicles[handle].id); })
}

sg_status sg_add_vehicle(const char* id, const char* const* edges, int32_t n_edges, double length, double width,
                         const char* vclass, int32_t depart_lane, double depart_pos, double speed, int32_t* handle) {
    if (n_edges < 1) return fail(SG_BAD_ARGUMENT, std::string("vehicle '") + id + "' needs a route of at least one edge");
    GUARD({
        const std::string vid(id);
        std::vector<std::string> route_edges(edges, edges + n_edges);
        // One-edge routes are shared; longer ones belong to their vehicle (one
        // for each time it is added: a vehicle can leave and come back).
        const std::string route = n_edges == 1 ? "sg_route_" + route_edges[0] : "sg_route_of_" + vid + "#" + std::to_string(g.routes.size());
        if (g.routes.insert(route).second) libsumo::Route::add(route, route_edges);
        const std::string type = "sg_type_" + vid;
        if (g.types.insert(type).second) libsumo::VehicleType::copy("DEFAULT_VEHTYPE", type);
        libsumo::VehicleType::setLength(type, length);
        libsumo::VehicleType::setWidth(type, width);
        libsumo::VehicleType::setVehicleClass(type, vclass);
        libsumo::VehicleType::setMinGap(type, 1.5);
        libsumo::VehicleType::setMaxSpeed(type, 100.0);
        const std::string lane = depart_lane < 0 ? "first" : std::to_string(depart_lane);
        const std::string pos = depart_pos < 0 ? "base" : std::to_string(depart_pos);
        libsumo::Vehicle::add(vid, route, type, "now", lane, pos, std::to_string(speed < 0 ? 0.0 : speed));
        *handle = vehicle_handle(vid);
    })
}

sg_status sg_best_lanes(int32_t handle, sg_best_lane* buf, int32_t cap, int32_t* n_out) {
    if (!valid_handle(handle)) return fail(SG_BAD_ARGUMENT, "unknown vehicle handle " + std::to_string(handle));
    GUARD({
        const std::vector<libsumo::TraCIBestLanesData> best = libsumo::Vehicle::getBestLanes(g.vehicles[handle].id);
        *n_out = static_cast<int32_t>(best.size());
        if (*n_out > cap) return fail(SG_BAD_ARGUMENT, "best-lane buffer too small");
        for (size_t i = 0; i < best.size(); ++i) {
            sg_best_lane& b = buf[i];
            auto lane = g.lane_index.find(best[i].laneID);
            b.lane = lane == g.lane_index.end() ? -1 : lane->second;
            b.length = best[i].length;
            b.offset = best[i].bestLaneOffset;
            b.allows_continuation = best[i].allowsContinuation ? 1 : 0;
            b.n_next = 0;
            for (const std::string& next : best[i].continuationLanes) {
                if (b.n_next == SG_BEST_LANE_NEXT) break;
                auto it = g.lane_index.find(next);
                if (it != g.lane_index.end()) b.next[b.n_next++] = it->second;
            }
        }
    })
}

sg_status sg_vehicle_route(int32_t handle, const char** out) {
    if (!valid_handle(handle)) return fail(SG_BAD_ARGUMENT, "unknown vehicle handle " + std::to_string(handle));
    GUARD({
        static std::string r;
        joined(libsumo::Vehicle::getRoute(g.vehicles[handle].id), r);
        *out = r.c_str();
    })
}

sg_status sg_vehicle_emergency_decel(int32_t handle, double* out) {
    if (!valid_handle(handle)) return fail(SG_BAD_ARGUMENT, "unknown vehicle handle " + std::to_string(handle));
    GUARD({ *out = libsumo::Vehicle::getEmergencyDecel(g.vehicles[handle].id); })
}

sg_status sg_change_target(int32_t handle, const char* target) {
    if (!valid_handle(handle)) return fail(SG_BAD_ARGUMENT, "unknown vehicle handle " + std::to_string(handle));
    GUARD({ libsumo::Vehicle::changeTarget(g.vehicles[handle].id, target); })
}

sg_status sg_set_route(int32_t handle, const char* const* edges, int32_t n_edges) {
    if (!valid_handle(handle)) return fail(SG_BAD_ARGUMENT, "unknown vehicle handle " + std::to_string(handle));
    GUARD({ libsumo::Vehicle::setRoute(g.vehicles[handle].id, std::vector<std::string>(edges, edges + n_edges)); })
}

sg_status sg_control(const int32_t* handles, const double* x, const double* y, const double* angle_deg,
                     const double* speed, const int32_t* lane, const double* lane_pos, int32_t n,
                     uint8_t* failed, int32_t* n_failed) {
    g.control_errors.assign(static_cast<size_t>(n < 0 ? 0 : n), std::string());
    *n_failed = 0;
    for (int32_t i = 0; i < n; ++i) {
        failed[i] = 0;
        if (!valid_handle(handles[i])) {
            return fail(SG_BAD_ARGUMENT, "unknown vehicle handle " + std::to_string(handles[i]));
        }
        const std::string& id = g.vehicles[handles[i]].id;
        try {
            bool moved = false;
            if (valid_lane(lane[i]) && !g.lanes[lane[i]].internal && lane_pos[i] >= 0.0 && lane_pos[i] <= g.lanes[lane[i]].length) {
                try {
                    libsumo::Vehicle::moveTo(id, g.lanes[lane[i]].id, lane_pos[i]);
                    moved = true;
                } catch (const std::exception&) {
                    // not on its route after all: the pose below
                }
            }
            if (!moved) {
                // a lane without a position is a hint for the map matching
                std::string edge;
                int lane_index = -1;
                if (valid_lane(lane[i])) {
                    const std::string& lane_id = g.lanes[lane[i]].id;
                    edge = lane_id.substr(0, lane_id.rfind('_'));
                    lane_index = g.lanes[lane[i]].index_in_edge;
                }
                libsumo::Vehicle::moveToXY(id, edge, lane_index, x[i], y[i], angle_deg[i], 2, 12.0);
            }
            libsumo::Vehicle::setSpeed(id, speed[i]);
        } catch (const std::exception& e) {
            failed[i] = 1;
            g.control_errors[i] = e.what();
            ++*n_failed;
        } catch (...) {
            failed[i] = 1;
            g.control_errors[i] = "unknown C++ exception";
            ++*n_failed;
        }
    }
    return SG_OK;
}

const char* sg_control_error(int32_t index) {
    if (index < 0 || static_cast<size_t>(index) >= g.control_errors.size()) return "";
    return g.control_errors[index].c_str();
}

int32_t sg_lane_count(void) { return static_cast<int32_t>(g.lanes.size()); }

sg_status sg_lane_id(int32_t lane, const char** out) {
    if (!valid_lane(lane)) return fail(SG_BAD_ARGUMENT, "unknown lane index " + std::to_string(lane));
    *out = g.lanes[lane].id.c_str();
    return SG_OK;
}

sg_status sg_lane_index_of(const char* id, int32_t* out) {
    auto it = g.lane_index.find(id);
    if (it == g.lane_index.end()) return fail(SG_BAD_ARGUMENT, std::string("unknown lane id '") + id + "'");
    *out = it->second;
    return SG_OK;
}

sg_status sg_lane_info(int32_t lane, int32_t* edge, int32_t* index_in_edge, double* width, double* length,
                       double* max_speed, int32_t* is_internal, int32_t* is_urban, int32_t* shape_points) {
    if (!valid_lane(lane)) return fail(SG_BAD_ARGUMENT, "unknown lane index " + std::to_string(lane));
    const Lane& l = g.lanes[lane];
    *edge = l.edge;
    *index_in_edge = l.index_in_edge;
    *width = l.width;
    *length = l.length;
    *max_speed = l.max_speed;
    *is_internal = l.internal ? 1 : 0;
    *is_urban = l.urban ? 1 : 0;
    *shape_points = static_cast<int32_t>(l.shape.size() / 2);
    return SG_OK;
}

sg_status sg_lane_shape(int32_t lane, double* xy, int32_t cap) {
    if (!valid_lane(lane)) return fail(SG_BAD_ARGUMENT, "unknown lane index " + std::to_string(lane));
    const Lane& l = g.lanes[lane];
    if (static_cast<size_t>(cap) * 2 < l.shape.size()) return fail(SG_BAD_ARGUMENT, "shape buffer too small");
    for (size_t i = 0; i < l.shape.size(); ++i) xy[i] = l.shape[i];
    return SG_OK;
}

sg_status sg_lane_successors(int32_t lane, int32_t* out, int32_t cap, int32_t* n_out) {
    if (!valid_lane(lane)) return fail(SG_BAD_ARGUMENT, "unknown lane index " + std::to_string(lane));
    const Lane& l = g.lanes[lane];
    *n_out = static_cast<int32_t>(l.successors.size());
    if (static_cast<int32_t>(l.successors.size()) > cap) return fail(SG_BAD_ARGUMENT, "successor buffer too small");
    for (size_t i = 0; i < l.successors.size(); ++i) out[i] = l.successors[i];
    return SG_OK;
}

int32_t sg_edge_count(void) { return static_cast<int32_t>(g.edges.size()); }

sg_status sg_edge_id(int32_t edge, const char** out) {
    if (edge < 0 || static_cast<size_t>(edge) >= g.edges.size())
        return fail(SG_BAD_ARGUMENT, "unknown edge index " + std::to_string(edge));
    *out = g.edges[edge].c_str();
    return SG_OK;
}

sg_status sg_vclass_name(int32_t vclass, const char** out) {
    if (vclass < 0 || static_cast<size_t>(vclass) >= g.vclasses.size())
        return fail(SG_BAD_ARGUMENT, "unknown vehicle class index " + std::to_string(vclass));
    *out = g.vclasses[vclass].c_str();
    return SG_OK;
}

sg_status sg_vtype_name(int32_t vtype, const char** out) {
    if (vtype < 0 || static_cast<size_t>(vtype) >= g.vtypes.size())
        return fail(SG_BAD_ARGUMENT, "unknown vehicle type index " + std::to_string(vtype));
    *out = g.vtypes[vtype].c_str();
    return SG_OK;
}

}  // extern "C"
