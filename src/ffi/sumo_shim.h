/*
 * sumo_shim.h: the plain C interface sumo-gail uses to drive libsumo (C++).
 *
 * Every function returns an sg_status. On anything but SG_OK the message of
 * the C++ exception that caused it is kept and read with sg_last_error(); no
 * exception ever leaves the shim. libsumo holds one simulation per process, so
 * this interface is process-global as well; the Rust wrapper enforces that.
 *
 * Vehicles are named by a "handle": a small integer the shim assigns the first
 * time it sees a vehicle id and never reuses during one loaded simulation. The
 * hot path (sg_read_vehicles, sg_control) works on handles and caller-provided
 * buffers, so no string crosses the boundary per vehicle per step.
 *
 * Units and frames are SUMO's own here (front-bumper position, degrees
 * clockwise from north); the Rust wrapper converts them once.
 */
#ifndef SUMO_GAIL_SHIM_H
#define SUMO_GAIL_SHIM_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef enum sg_status {
    SG_OK = 0,
    /* libsumo::TraCIException: a bad id or argument; the simulation goes on */
    SG_TRACI_ERROR = 1,
    /* libsumo::FatalTraCIError: the simulation cannot go on */
    SG_FATAL_ERROR = 2,
    /* any other std::exception (SUMO's ProcessError for a bad config, ...) */
    SG_OTHER_ERROR = 3,
    /* an argument the shim itself rejects (unknown handle, buffer too small) */
    SG_BAD_ARGUMENT = 4
} sg_status;

/* One vehicle as read in one step. */
typedef struct sg_vehicle_state {
    int32_t handle;
    /* index into the lane table (sg_lane_*), -1 if SUMO reports no lane */
    int32_t lane;
    /* index into the vehicle-class table (sg_vclass_name), cached per vehicle */
    int32_t vclass;
    /* index into the vehicle-type table (sg_vtype_name), cached per vehicle */
    int32_t vtype;
    double x, y;        /* front bumper, network metres */
    double angle_deg;   /* SUMO angle: degrees clockwise from north */
    double speed;       /* m/s */
    double accel;       /* m/s^2, as SUMO computed it for the last step */
    double length;      /* m, cached per vehicle */
    double width;       /* m, cached per vehicle */
    double lane_pos;    /* m along the lane */
    double lateral;     /* m, SUMO's lateral lane position (left positive) */
    int32_t signals;    /* SUMO's signal bits (1: right blinker, 2: left blinker, ...) */
} sg_vehicle_state;

/* Lanes a vehicle's route continues on, per lane of its current edge (SUMO's
 * "best lanes"): how far the lane carries it along its route without a lane
 * change (from the lane's start), how many lane changes lead to the best lane
 * (positive: left), and the first lanes of its continuation (lane table indices,
 * normal lanes only). */
#define SG_BEST_LANE_NEXT 8
typedef struct sg_best_lane {
    int32_t lane;
    double length;
    int32_t offset;
    int32_t allows_continuation;
    int32_t n_next;
    int32_t next[SG_BEST_LANE_NEXT];
} sg_best_lane;

const char* sg_last_error(void);

/* Loads a simulation from command-line style arguments (without the program
 * name), e.g. {"-c", "x.sumocfg", "--seed", "1"}. Builds the lane table. */
sg_status sg_load(const char* const* args, int32_t n_args);
/* The same, in sumo-gui (in process; `gui_binary` is the sumo-gui program,
 * which libsumo only uses to tell that the GUI is wanted), started at once
 * (the shim adds --start). Needs a display. */
sg_status sg_start_gui(const char* gui_binary, const char* const* args, int32_t n_args);
sg_status sg_close(void);

/* A vehicle's colour in the GUI (and in SUMO's outputs that carry colour). */
sg_status sg_set_color(int32_t handle, uint8_t r, uint8_t g, uint8_t b, uint8_t a);
/* The GUI's main view follows this vehicle. */
sg_status sg_gui_track(int32_t handle);
/* The GUI's main view zoom, in percent. */
sg_status sg_gui_zoom(double zoom);
/* Asks for a screenshot of the GUI's main view; sumo-gui writes it at the
 * end of the next simulation step. width / height -1: the view's size. */
sg_status sg_gui_screenshot(const char* file, int32_t width, int32_t height);
/* 1 if a simulation is loaded (libsumo's own view). */
int32_t sg_is_loaded(void);

/* The value of a SUMO option as SUMO holds it (e.g. "lateral-resolution").
 * The pointer stays valid until the next call. */
sg_status sg_option(const char* name, const char** out);

sg_status sg_step(void);
sg_status sg_time(double* out);
sg_status sg_delta_t(double* out);
sg_status sg_end_time(double* out);
/* Number of vehicles that are loaded or waiting to be inserted (SUMO's
 * "min expected number"); 0 means the scenario has run out. */
sg_status sg_min_expected(int32_t* out);

/* The vehicles SUMO built (loaded) and inserted (departed) in the last step,
 * as newline-separated ids (empty when none). Valid until the next call. */
sg_status sg_departures(const char** loaded, const char** departed);
/* Vehicles loaded but still waiting to be inserted, newline-separated. */
sg_status sg_pending(const char** out);
/* *out = 1 if SUMO still holds vehicle `id` (in the network, or loaded and
 * waiting to depart), 0 if it deleted it or never had it. */
sg_status sg_vehicle_known(const char* id, int32_t* out);
/* Every vType id SUMO knows now, newline-separated. */
sg_status sg_vtype_ids(const char** out);
/* Sets a driver parameter of vType `type` for the vehicles created from it
 * later: "tau", "sigma" (imperfection), "speedFactor", "speedDev", "accel",
 * "decel", "minGap". Another name is SG_BAD_ARGUMENT. */
sg_status sg_vtype_set(const char* type, const char* param, double value);
/* SUMO's version string (e.g. "SUMO 1.15.0"). */
sg_status sg_version(const char** out);

/* Fills buf with every vehicle in the network, in SUMO's order. If cap is too
 * small nothing is written, *n_out holds the number needed and the status is
 * SG_BAD_ARGUMENT. */
sg_status sg_read_vehicles(sg_vehicle_state* buf, int32_t cap, int32_t* n_out);
/* The SUMO id of a handle. The pointer stays valid until the next sg_load. */
sg_status sg_vehicle_id(int32_t handle, const char** out);
/* The handle of a SUMO vehicle id that is in the network now. */
sg_status sg_vehicle_handle(const char* id, int32_t* out);
/* The handle an id has or will have once SUMO holds a vehicle of that id,
 * whether or not it holds one now (the same for the whole simulation). */
sg_status sg_vehicle_key(const char* id, int32_t* out);

/* Takes a vehicle away from SUMO's driver models (speed mode 0, lane-change
 * mode 0) or gives it back (SUMO's defaults). */
sg_status sg_take_over(int32_t handle);
sg_status sg_release(int32_t handle);
sg_status sg_remove(int32_t handle);

/* Adds a vehicle with its own type (length, width, SUMO vClass) on the route
 * `edges`, departing now at `speed`. With depart_lane < 0 it waits for the next
 * sg_control to put it somewhere (a replayed log); otherwise SUMO inserts it on
 * that lane of the first edge at depart_pos (front bumper, m) and drives it. */
sg_status sg_add_vehicle(const char* id, const char* const* edges, int32_t n_edges, double length,
                         double width, const char* vclass, int32_t depart_lane, double depart_pos,
                         double speed, int32_t* handle);
/* The best lanes of a vehicle in the network (see sg_best_lane). Same
 * buffer rule as sg_read_vehicles. */
sg_status sg_best_lanes(int32_t handle, sg_best_lane* buf, int32_t cap, int32_t* n_out);
/* The edges of a vehicle's route, newline-separated. */
sg_status sg_vehicle_route(int32_t handle, const char** out);
/* The hardest a vehicle can brake, m/s^2, positive (its vType's emergencyDecel). */
sg_status sg_vehicle_emergency_decel(int32_t handle, double* out);
/* Routes a vehicle from where it is to edge `target` (SUMO's own router). */
sg_status sg_change_target(int32_t handle, const char* target);
/* Replaces a vehicle's route (it must start with the vehicle's current edge). */
sg_status sg_set_route(int32_t handle, const char* const* edges, int32_t n_edges);

/* Moves n vehicles: moveToXY(keepRoute 2) to the front-bumper pose and
 * setSpeed. Where lane[i] >= 0 names a (non-internal) lane of the edge the
 * vehicle is on (the caller checks: asking libsumo about a vehicle off the
 * road can crash it), moveTo(lane, lane_pos[i]) instead, no map matching; the
 * vehicle then drives its speed through the step, so lane_pos[i] is where the
 * front starts the step; moveToXY where libsumo refuses the moveTo. A lane
 * with lane_pos[i] < 0 is a hint for moveToXY's map matching (its edge and
 * index, which libsumo weighs above distance and angle). Every
 * vehicle is tried; failed[i] is set to 1 where libsumo refused, and its
 * message is kept for sg_control_error(i). *n_failed counts them. The status
 * is SG_OK unless an argument is bad. */
sg_status sg_control(const int32_t* handles, const double* x, const double* y,
                     const double* angle_deg, const double* speed,
                     const int32_t* lane, const double* lane_pos, int32_t n,
                     uint8_t* failed, int32_t* n_failed);
const char* sg_control_error(int32_t index);

/* The lane table, built at load time from every lane SUMO reports (internal
 * junction lanes included). */
int32_t sg_lane_count(void);
sg_status sg_lane_id(int32_t lane, const char** out);
sg_status sg_lane_index_of(const char* id, int32_t* out);
/* Edge of a lane: edge table index and the lane's index within the edge
 * (0 = rightmost); is_urban: its end is an urban junction (a traffic light,
 * right before left, a stop), not a highway merge or diverge. */
sg_status sg_lane_info(int32_t lane, int32_t* edge, int32_t* index_in_edge,
                       double* width, double* length, double* max_speed,
                       int32_t* is_internal, int32_t* is_urban, int32_t* shape_points);
/* Writes shape_points (x, y) pairs into xy (2 * cap doubles). */
sg_status sg_lane_shape(int32_t lane, double* xy, int32_t cap);
/* Successor lanes (through the internal junction lane where there is one). */
sg_status sg_lane_successors(int32_t lane, int32_t* out, int32_t cap, int32_t* n_out);
int32_t sg_edge_count(void);
sg_status sg_edge_id(int32_t edge, const char** out);

sg_status sg_vclass_name(int32_t vclass, const char** out);
sg_status sg_vtype_name(int32_t vtype, const char** out);

#ifdef __cplusplus
}
#endif

#endif
