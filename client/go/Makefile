# Go client for armpose.v1.  `make` = build + vet + test (the generated armposepb/ is
# committed); `make gen` regenerates it, `make check-gen` fails when it is stale.
# PROTO_DIR: import root holding armpose/v1/*.proto (default ../../proto).
PROTO_DIR ?= $(CURDIR)/../../proto

.PHONY: all gen check-gen build vet test clean
all: build vet test

gen:
	./gen.sh "$(PROTO_DIR)"

check-gen: gen
	git diff --exit-code -I '^//[[:space:]]+protoc[[:space:]]+v' -- armposepb
	test -z "$$(git ls-files --others --exclude-standard -- armposepb)"

build:
	go build ./...

vet:
	go vet ./...

test:
	go test ./...

clean:
	rm -rf bin
