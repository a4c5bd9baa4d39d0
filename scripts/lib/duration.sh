# Sourced by the chain scripts (study-scale.sh, dt-rule.sh, full-tier.sh): their --max-wall.
# seconds D: a duration like 2h40m, 45m, 90s or 1h in seconds on stdout; status 1 if D is not one.
seconds() {
    local d=$1 total=0 n
    [[ $d =~ ^([0-9]+h)?([0-9]+m)?([0-9]+s)?$ && -n $d ]] || return 1
    for n in h m s; do
        if [[ $d =~ ([0-9]+)$n ]]; then
            case $n in h) total=$((total + BASH_REMATCH[1] * 3600)) ;; m) total=$((total + BASH_REMATCH[1] * 60)) ;; s) total=$((total + BASH_REMATCH[1])) ;; esac
        fi
    done
    echo "$total"
}
# deadline_from D: sets `deadline` (epoch seconds) to D from now; exits 2 naming --max-wall if D
# is not a duration.
deadline_from() {
    local t
    t=$(seconds "$1") || { echo "error: --max-wall: '$1' is not a duration like 2h40m, 45m or 90s" >&2; exit 2; }
    deadline=$(( $(date +%s) + t ))
}
