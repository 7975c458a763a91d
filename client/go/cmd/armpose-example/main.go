// Command armpose-example sends keypoints to an ArmPose server and prints the best
// posture per frame.
//
//	armpose-example [-server host:port] [-batch] request.json
//
// request.json uses the JSON schema of `armpose solve` (a tests/vectors/*.json file works
// too: its "request" is used). -batch sends every frame in one SolveBatch call instead
// of one SolveFrame call per frame. The server defaults to $ARMPOSE_SERVER, else
// 127.0.0.1:50051.
package main

import (
	"context"
	"flag"
	"fmt"
	"math"
	"os"
	"time"

	"github.com/armpose/armpose/client/go/armpose"
	pb "github.com/armpose/armpose/client/go/armposepb"
)

func main() {
	def := os.Getenv("ARMPOSE_SERVER")
	if def == "" {
		def = "127.0.0.1:50051"
	}
	server := flag.String("server", def, "ArmPose server host:port")
	batch := flag.Bool("batch", false, "send all frames in one SolveBatch call")
	flag.Usage = func() {
		fmt.Fprintln(os.Stderr, "usage: armpose-example [-server host:port] [-batch] request.json")
		flag.PrintDefaults()
	}
	flag.Parse()
	if flag.NArg() != 1 {
		flag.Usage()
		os.Exit(2)
	}
	if err := run(*server, flag.Arg(0), *batch); err != nil {
		fmt.Fprintln(os.Stderr, "armpose-example:", err)
		os.Exit(1)
	}
}

func run(server, path string, batch bool) error {
	req, err := armpose.LoadJSONRequest(path)
	if err != nil {
		return err
	}
	c, err := armpose.Dial(server)
	if err != nil {
		return err
	}
	defer c.Close()
	ctx, cancel := context.WithTimeout(context.Background(), 30*time.Second)
	defer cancel()
	if batch {
		breq, err := req.SolveBatchRequest(0, req.FrameCount())
		if err != nil {
			return err
		}
		res, err := c.SolveBatch(ctx, breq)
		if err != nil {
			return err
		}
		per, err := armpose.CandidatesPerFrame(res.GetCandidates())
		if err != nil {
			return err
		}
		status, _ := armpose.Ints(res.GetStatus())
		for i := range per {
			printFrame(i, pb.FrameStatus(status[i]), per[i])
		}
		for _, e := range res.GetErrors() {
			fmt.Printf("frame %d: error in %s: %s\n", e.GetFrameIndex(), e.GetField(), e.GetReason())
		}
		return nil
	}
	for i := 0; i < req.FrameCount(); i++ {
		freq, err := req.SolveFrameRequest(i)
		if err != nil {
			return err
		}
		res, err := c.SolveFrame(ctx, freq)
		if err != nil {
			fmt.Printf("frame %d: %v (field %q)\n", i, armpose.Code(err), armpose.Field(err))
			continue
		}
		printFrame(i, res.GetStatus(), res.GetCandidates())
	}
	return nil
}

func printFrame(i int, status pb.FrameStatus, candidates []*pb.Candidate) {
	if len(candidates) == 0 {
		fmt.Printf("frame %d: %v, no candidate\n", i, status)
		return
	}
	b := candidates[0]
	verdict := "implausible"
	if b.GetPlausible() {
		verdict = "plausible"
	}
	q := b.GetJointAnglesRad()
	deg := func(x float64) float64 { return x * 180 / math.Pi }
	e, w := b.GetElbowInCameraM(), b.GetWristInCameraM()
	fmt.Printf("frame %d: %v, %d candidate(s); best slot %d (%s) q_deg = [%.1f, %.1f, %.1f, %.1f] "+
		"elbow_cam_m = [%.3f, %.3f, %.3f] wrist_cam_m = [%.3f, %.3f, %.3f] cost %.4f flags 0x%x\n",
		i, status, len(candidates), b.GetSlot(), verdict, deg(q[0]), deg(q[1]), deg(q[2]), deg(q[3]),
		e.GetX(), e.GetY(), e.GetZ(), w.GetX(), w.GetY(), w.GetZ(), b.GetCost().GetTotal(), b.GetFlags())
}
