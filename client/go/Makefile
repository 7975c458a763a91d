# Go client for armpose.v1.  `make` = gen + build + vet + test.
# PROTO_DIR: import root holding armpose/v1/*.proto (default ../../proto).
PROTO_DIR ?= $(CURDIR)/../../proto

.PHONY: all gen build vet test clean
all: gen build vet test

gen:
	./gen.sh "$(PROTO_DIR)"

build: gen
	go build ./...

vet: gen
	go vet ./...

test: gen
	go test ./...

clean:
	rm -f armposepb/*.pb.go
