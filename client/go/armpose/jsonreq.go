package armpose

import (
	"encoding/json"
	"fmt"
	"math"
	"os"

	pb "github.com/armpose/armpose/client/go/armposepb"
	"google.golang.org/protobuf/proto"
	"google.golang.org/protobuf/reflect/protoreflect"
)

// JSONRequest is a request written in the JSON schema of `armpose solve` (and of the
// shared test vectors, tests/vectors/*.json):
//
//	{"camera": {"fx", "fy", "cx", "cy", "skew"?, "distortion"?, "width"?, "height"?},
//	 "side"?: "right"|"left", "upper_arm_m"?, "forearm_m"?, "torso_rotation"?: [[3],[3],[3]],
//	 "options"?: {...}, "frames": [{"elbow_px": [u, v], "wrist_px": [u, v],
//	   "shoulder": {"position_in_camera_m": [x, y, z]} | {"pixel_px": [u, v], "depth_m": z}
//	             | {"pixel_px": [u, v], "scale_free": true},
//	   "elbow_confidence"?, "wrist_confidence"?, "upper_arm_m"?, "forearm_m"?,
//	   "torso_rotation"?, "timestamp_s"?}, ...]}
//
// JSON has no NaN: the strings "NaN", "Infinity", "-Infinity" stand for them.
type JSONRequest struct {
	doc     map[string]any
	frames  []map[string]any
	camera  *pb.Camera
	side    pb.ArmSide
	options *pb.SolveOptions
}

// LoadJSONRequest reads a request file; a test vector's "request" is used.
func LoadJSONRequest(path string) (*JSONRequest, error) {
	raw, err := os.ReadFile(path)
	if err != nil {
		return nil, err
	}
	var doc map[string]any
	if err := json.Unmarshal(raw, &doc); err != nil {
		return nil, fmt.Errorf("%s: %w", path, err)
	}
	if r, ok := doc["request"].(map[string]any); ok {
		doc = r
	}
	return NewJSONRequest(doc)
}

// Number reads a JSON number, or one of the strings "NaN", "Infinity", "-Infinity".
func Number(v any, path string) (float64, error) {
	switch x := v.(type) {
	case float64:
		return x, nil
	case string:
		switch x {
		case "NaN":
			return math.NaN(), nil
		case "Infinity":
			return math.Inf(1), nil
		case "-Infinity":
			return math.Inf(-1), nil
		}
	}
	return 0, fmt.Errorf("%s: must be a number, got %v", path, v)
}

func numbers(v any, size int, path string) ([]float64, error) {
	list, ok := v.([]any)
	if !ok || len(list) != size {
		return nil, fmt.Errorf("%s: must be a list of %d numbers", path, size)
	}
	out := make([]float64, size)
	for i, x := range list {
		f, err := Number(x, fmt.Sprintf("%s[%d]", path, i))
		if err != nil {
			return nil, err
		}
		out[i] = f
	}
	return out, nil
}

func rows3(v any, path string) ([]float64, error) {
	list, ok := v.([]any)
	if !ok || len(list) != 3 {
		return nil, fmt.Errorf("%s: must be 3 rows of 3 numbers", path)
	}
	var out []float64
	for i, row := range list {
		r, err := numbers(row, 3, fmt.Sprintf("%s[%d]", path, i))
		if err != nil {
			return nil, err
		}
		out = append(out, r...)
	}
	return out, nil
}

// NewJSONRequest checks the request-wide parts of a decoded JSON request.
func NewJSONRequest(doc map[string]any) (*JSONRequest, error) {
	r := &JSONRequest{doc: doc, side: pb.ArmSide_ARM_SIDE_RIGHT}
	if fs, ok := doc["frames"].([]any); ok {
		for _, f := range fs {
			m, ok := f.(map[string]any)
			if !ok {
				return nil, fmt.Errorf("frames: every frame must be an object")
			}
			r.frames = append(r.frames, m)
		}
	} else if f, ok := doc["frame"].(map[string]any); ok {
		r.frames = []map[string]any{f}
	}
	if len(r.frames) == 0 {
		return nil, fmt.Errorf("frames: give 'frame' or a non-empty 'frames' list")
	}
	c, ok := doc["camera"].(map[string]any)
	if !ok {
		return nil, fmt.Errorf("camera: missing")
	}
	get := func(key string) (float64, error) {
		v, ok := c[key]
		if !ok {
			return 0, fmt.Errorf("camera.%s: missing", key)
		}
		return Number(v, "camera."+key)
	}
	cam := &pb.Camera{}
	var err error
	if cam.FxPx, err = get("fx"); err != nil {
		return nil, err
	}
	if cam.FyPx, err = get("fy"); err != nil {
		return nil, err
	}
	if cam.CxPx, err = get("cx"); err != nil {
		return nil, err
	}
	if cam.CyPx, err = get("cy"); err != nil {
		return nil, err
	}
	if _, ok := c["skew"]; ok {
		if cam.SkewPx, err = get("skew"); err != nil {
			return nil, err
		}
	}
	if d, ok := c["distortion"].([]any); ok {
		for i, v := range d {
			f, err := Number(v, fmt.Sprintf("camera.distortion[%d]", i))
			if err != nil {
				return nil, err
			}
			cam.Distortion = append(cam.Distortion, f)
		}
	}
	if w, ok := c["width"].(float64); ok {
		cam.WidthPx = uint32(w)
	}
	if h, ok := c["height"].(float64); ok {
		cam.HeightPx = uint32(h)
	}
	r.camera = cam
	switch s, _ := doc["side"].(string); s {
	case "", "right":
		r.side = pb.ArmSide_ARM_SIDE_RIGHT
	case "left":
		r.side = pb.ArmSide_ARM_SIDE_LEFT
	default:
		return nil, fmt.Errorf("side: must be 'right' or 'left', got %q", s)
	}
	if o, ok := doc["options"].(map[string]any); ok {
		opts := &pb.SolveOptions{}
		fields := opts.ProtoReflect().Descriptor().Fields()
		for key, v := range o {
			fd := fields.ByName(protoreflect.Name(key))
			if fd == nil {
				return nil, fmt.Errorf("options.%s: unknown option", key)
			}
			if fd.Kind() == protoreflect.BoolKind {
				b, ok := v.(bool)
				if !ok {
					return nil, fmt.Errorf("options.%s: must be true or false", key)
				}
				opts.ProtoReflect().Set(fd, protoreflect.ValueOfBool(b))
				continue
			}
			f, err := Number(v, "options."+key)
			if err != nil {
				return nil, err
			}
			opts.ProtoReflect().Set(fd, protoreflect.ValueOfFloat64(f))
		}
		r.options = opts
	}
	return r, nil
}

// FrameCount is the number of frames.
func (r *JSONRequest) FrameCount() int { return len(r.frames) }

// override returns the frame's value of key, else the request's, else nil.
func (r *JSONRequest) override(f map[string]any, key string) any {
	if v, ok := f[key]; ok {
		return v
	}
	return r.doc[key]
}

type shoulderMode int

const (
	modePosition shoulderMode = iota
	modeDepth
	modeScaleFree
)

func modeOf(s map[string]any) shoulderMode {
	if _, ok := s["position_in_camera_m"]; ok {
		return modePosition
	}
	if sf, _ := s["scale_free"].(bool); sf {
		return modeScaleFree
	}
	return modeDepth
}

func (r *JSONRequest) shoulder(i int) (map[string]any, error) {
	s, ok := r.frames[i]["shoulder"].(map[string]any)
	if !ok {
		return nil, fmt.Errorf("frames[%d].shoulder: missing", i)
	}
	return s, nil
}

// SolveFrameRequest is the SolveFrame request of frame i (per-frame lengths and torso
// rotation override the request's).
func (r *JSONRequest) SolveFrameRequest(i int) (*pb.SolveFrameRequest, error) {
	f := r.frames[i]
	path := fmt.Sprintf("frames[%d]", i)
	req := &pb.SolveFrameRequest{Camera: r.camera, Side: r.side, Options: r.options,
		Selection: pb.CandidateSelection_CANDIDATE_SELECTION_ALL}
	s, err := r.shoulder(i)
	if err != nil {
		return nil, err
	}
	switch modeOf(s) {
	case modePosition:
		p, err := numbers(s["position_in_camera_m"], 3, path+".shoulder.position_in_camera_m")
		if err != nil {
			return nil, err
		}
		req.Shoulder = &pb.Shoulder{Mode: &pb.Shoulder_PositionInCameraM{PositionInCameraM: &pb.Vec3{X: p[0], Y: p[1], Z: p[2]}}}
	case modeDepth:
		px, err := numbers(s["pixel_px"], 2, path+".shoulder.pixel_px")
		if err != nil {
			return nil, err
		}
		d, err := Number(s["depth_m"], path+".shoulder.depth_m")
		if err != nil {
			return nil, err
		}
		req.Shoulder = &pb.Shoulder{Mode: &pb.Shoulder_Depth{Depth: &pb.ShoulderDepth{UPx: px[0], VPx: px[1], DepthM: d}}}
	case modeScaleFree:
		px, err := numbers(s["pixel_px"], 2, path+".shoulder.pixel_px")
		if err != nil {
			return nil, err
		}
		req.Shoulder = &pb.Shoulder{Mode: &pb.Shoulder_ScaleFree{ScaleFree: &pb.ShoulderScaleFree{UPx: px[0], VPx: px[1]}}}
	}
	e, err := numbers(f["elbow_px"], 2, path+".elbow_px")
	if err != nil {
		return nil, err
	}
	w, err := numbers(f["wrist_px"], 2, path+".wrist_px")
	if err != nil {
		return nil, err
	}
	req.Elbow = &pb.Keypoint{UPx: e[0], VPx: e[1]}
	req.Wrist = &pb.Keypoint{UPx: w[0], VPx: w[1]}
	if v, ok := f["elbow_confidence"]; ok {
		c, err := Number(v, path+".elbow_confidence")
		if err != nil {
			return nil, err
		}
		req.Elbow.Confidence = proto.Float64(c)
	}
	if v, ok := f["wrist_confidence"]; ok {
		c, err := Number(v, path+".wrist_confidence")
		if err != nil {
			return nil, err
		}
		req.Wrist.Confidence = proto.Float64(c)
	}
	if v := r.override(f, "upper_arm_m"); v != nil {
		l, err := Number(v, "upper_arm_m")
		if err != nil {
			return nil, err
		}
		req.UpperArmM = proto.Float64(l)
	}
	if v := r.override(f, "forearm_m"); v != nil {
		l, err := Number(v, "forearm_m")
		if err != nil {
			return nil, err
		}
		req.ForearmM = proto.Float64(l)
	}
	if v := r.override(f, "torso_rotation"); v != nil {
		m, err := rows3(v, "torso_rotation")
		if err != nil {
			return nil, err
		}
		req.RotationCameraBody = &pb.Rotation3{RowMajor: m}
	}
	return req, nil
}

// FrameArrays packs frames [begin, end) (one shoulder mode). Frames without
// timestamp_s get i / 30 s.
func (r *JSONRequest) FrameArrays(begin, end int) (*pb.FrameArrays, error) {
	if end > len(r.frames) {
		end = len(r.frames)
	}
	if begin >= end {
		return nil, fmt.Errorf("frames: empty range")
	}
	n := uint32(end - begin)
	s0, err := r.shoulder(begin)
	if err != nil {
		return nil, err
	}
	mode := modeOf(s0)
	var perL1, perL2, perRot bool
	for _, f := range r.frames[begin:end] {
		_, a := f["upper_arm_m"]
		_, b := f["forearm_m"]
		_, c := f["torso_rotation"]
		perL1, perL2, perRot = perL1 || a, perL2 || b, perRot || c
	}
	var elbow, wrist, shoulder, shoulderPx, depth, l1, l2, rot, ce, cw, ts []float64
	for i := begin; i < end; i++ {
		f := r.frames[i]
		path := fmt.Sprintf("frames[%d]", i)
		e, err := numbers(f["elbow_px"], 2, path+".elbow_px")
		if err != nil {
			return nil, err
		}
		w, err := numbers(f["wrist_px"], 2, path+".wrist_px")
		if err != nil {
			return nil, err
		}
		elbow, wrist = append(elbow, e...), append(wrist, w...)
		s, err := r.shoulder(i)
		if err != nil {
			return nil, err
		}
		if modeOf(s) != mode {
			return nil, fmt.Errorf("%s.shoulder: a batch has one shoulder mode", path)
		}
		if mode == modePosition {
			p, err := numbers(s["position_in_camera_m"], 3, path+".shoulder.position_in_camera_m")
			if err != nil {
				return nil, err
			}
			shoulder = append(shoulder, p...)
		} else {
			px, err := numbers(s["pixel_px"], 2, path+".shoulder.pixel_px")
			if err != nil {
				return nil, err
			}
			shoulderPx = append(shoulderPx, px...)
			if mode == modeDepth {
				d, err := Number(s["depth_m"], path+".shoulder.depth_m")
				if err != nil {
					return nil, err
				}
				depth = append(depth, d)
			}
		}
		num := func(key string, def float64) (float64, error) {
			if v, ok := f[key]; ok {
				return Number(v, path+"."+key)
			}
			return def, nil
		}
		c1, err := num("elbow_confidence", 1)
		if err != nil {
			return nil, err
		}
		c2, err := num("wrist_confidence", 1)
		if err != nil {
			return nil, err
		}
		t, err := num("timestamp_s", float64(i)/30)
		if err != nil {
			return nil, err
		}
		ce, cw, ts = append(ce, c1), append(cw, c2), append(ts, t)
		length := func(key string, out *[]float64) error {
			v := r.override(f, key)
			if v == nil {
				return fmt.Errorf("%s.%s: per-frame lengths need the request's length for the others", path, key)
			}
			x, err := Number(v, path+"."+key)
			*out = append(*out, x)
			return err
		}
		if perL1 {
			if err := length("upper_arm_m", &l1); err != nil {
				return nil, err
			}
		}
		if perL2 {
			if err := length("forearm_m", &l2); err != nil {
				return nil, err
			}
		}
		if perRot {
			m := []float64{-1, 0, 0, 0, -1, 0, 0, 0, 1}
			if v := r.override(f, "torso_rotation"); v != nil {
				if m, err = rows3(v, path+".torso_rotation"); err != nil {
					return nil, err
				}
			}
			rot = append(rot, m...)
		}
	}
	a := &pb.FrameArrays{
		ElbowPx: Float64Array(elbow, n, 2), WristPx: Float64Array(wrist, n, 2),
		ElbowConfidence: Float64Array(ce, n), WristConfidence: Float64Array(cw, n),
		TimestampsS: Float64Array(ts, n),
	}
	if mode == modePosition {
		a.ShoulderInCameraM = Float64Array(shoulder, n, 3)
	} else {
		a.ShoulderPx = Float64Array(shoulderPx, n, 2)
		if mode == modeDepth {
			a.ShoulderDepthM = Float64Array(depth, n)
		}
	}
	if perL1 {
		a.UpperArmM = Float64Array(l1, n)
	}
	if perL2 {
		a.ForearmM = Float64Array(l2, n)
	}
	if perRot {
		a.RotationCameraBody = Float64Array(rot, n, 3, 3)
	}
	return a, nil
}

func (r *JSONRequest) shared() (l1, l2 *float64, rot *pb.Rotation3, err error) {
	if v, ok := r.doc["upper_arm_m"]; ok {
		x, e := Number(v, "upper_arm_m")
		if e != nil {
			return nil, nil, nil, e
		}
		l1 = proto.Float64(x)
	}
	if v, ok := r.doc["forearm_m"]; ok {
		x, e := Number(v, "forearm_m")
		if e != nil {
			return nil, nil, nil, e
		}
		l2 = proto.Float64(x)
	}
	if v, ok := r.doc["torso_rotation"]; ok {
		m, e := rows3(v, "torso_rotation")
		if e != nil {
			return nil, nil, nil, e
		}
		rot = &pb.Rotation3{RowMajor: m}
	}
	return l1, l2, rot, nil
}

// SolveBatchRequest packs frames [begin, end) into one SolveBatch request (all
// candidates, answer arrays as bytes).
func (r *JSONRequest) SolveBatchRequest(begin, end int) (*pb.SolveBatchRequest, error) {
	frames, err := r.FrameArrays(begin, end)
	if err != nil {
		return nil, err
	}
	l1, l2, rot, err := r.shared()
	if err != nil {
		return nil, err
	}
	return &pb.SolveBatchRequest{Camera: r.camera, Side: r.side, Frames: frames, UpperArmM: l1, ForearmM: l2,
		RotationCameraBody: rot, Options: r.options, Selection: pb.CandidateSelection_CANDIDATE_SELECTION_ALL,
		ResponseEncoding: pb.ArrayEncoding_ARRAY_ENCODING_BYTES}, nil
}

// TrackConfig is the session config of a TrackSequence stream for this request.
func (r *JSONRequest) TrackConfig(decoder string, lagFrames uint32) (*pb.TrackConfig, error) {
	l1, l2, rot, err := r.shared()
	if err != nil {
		return nil, err
	}
	return &pb.TrackConfig{Camera: r.camera, Side: r.side, UpperArmM: l1, ForearmM: l2, RotationCameraBody: rot,
		Options: r.options, Decoder: decoder, LagFrames: proto.Uint32(lagFrames),
		Selection:        pb.CandidateSelection_CANDIDATE_SELECTION_ALL,
		ResponseEncoding: pb.ArrayEncoding_ARRAY_ENCODING_BYTES}, nil
}
