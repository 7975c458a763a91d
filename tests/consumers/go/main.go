// Consumer of the ArmPose Go client from outside its module: consumer host:port
package main

import (
	"context"
	"fmt"
	"os"
	"time"

	"github.com/armpose/armpose/client/go/armpose"
	"github.com/armpose/armpose/client/go/armposepb"
)

func main() {
	if len(os.Args) != 2 {
		fmt.Fprintln(os.Stderr, "usage: consumer host:port")
		os.Exit(2)
	}
	c, err := armpose.Dial(os.Args[1])
	if err != nil {
		fmt.Fprintln(os.Stderr, "consumer:", err)
		os.Exit(1)
	}
	defer c.Close()
	ctx, cancel := context.WithTimeout(context.Background(), 30*time.Second)
	defer cancel()
	fk, err := c.ForwardKinematics(ctx, &armposepb.ForwardKinematicsRequest{JointAnglesRad: []float64{3.6, 1.3, 1.57, 1.2}})
	if err != nil {
		fmt.Fprintln(os.Stderr, "consumer:", err)
		os.Exit(1)
	}
	model, err := c.GetModel(ctx)
	if err != nil {
		fmt.Fprintln(os.Stderr, "consumer:", err)
		os.Exit(1)
	}
	e, w := fk.GetElbowInTorsoM(), fk.GetWristInTorsoM()
	fmt.Printf("model %s\n", model.GetName())
	fmt.Printf("elbow %.12f %.12f %.12f wrist %.12f %.12f %.12f\n", e.GetX(), e.GetY(), e.GetZ(), w.GetX(), w.GetY(), w.GetZ())
}
